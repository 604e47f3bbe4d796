#include "clients/qif/qif_validation.h"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <utility>

#include "core/conformity/conformity.h"

namespace rivet::qif {
namespace {

std::string Quoted(const std::filesystem::path& path) {
  std::string quoted = "'";
  for (const char c : path.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Each match of `pattern` in `text`: its captures 1 and 2.
std::vector<std::pair<std::string, std::string>> Pairs(const std::string& text, const std::string& pattern) {
  std::vector<std::pair<std::string, std::string>> pairs;
  const std::regex expression(pattern);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), expression); it != std::sregex_iterator();
       ++it)
    pairs.push_back({(*it)[1].str(), (*it)[2].str()});
  return pairs;
}

std::map<std::string, core::Limits> DefinitionLimits(const std::string& document) {
  std::map<std::string, core::Limits> limits;
  for (const auto& [id, body] : Pairs(document,
                                      "<UserDefinedLinearCharacteristicDefinition id=\"([0-9]+)\">"
                                      "([\\s\\S]*?)</UserDefinedLinearCharacteristicDefinition>")) {
    core::Limits& l = limits[id];
    l.upper_um = std::stod(FirstMatch(body, "<MaxValue>([^<]*)<"));
    if (body.find("<MinValue>") != std::string::npos)
      l.lower_um = std::stod(FirstMatch(body, "<MinValue>([^<]*)<"));
  }
  return limits;
}

// Item id -> its definition's limits, through the nominal.
std::map<std::string, core::Limits> ItemLimits(const std::string& document) {
  const std::map<std::string, core::Limits> definitions = DefinitionLimits(document);
  std::map<std::string, std::string> nominal_definition;
  for (const auto& [nominal, definition] :
       Pairs(document,
             "<UserDefinedLinearCharacteristicNominal id=\"([0-9]+)\">\\s*"
             "<CharacteristicDefinitionId>([0-9]+)<"))
    nominal_definition[nominal] = definition;
  std::map<std::string, core::Limits> items;
  for (const auto& [item, nominal] : Pairs(document,
                                           "<UserDefinedLinearCharacteristicItem id=\"([0-9]+)\">"
                                           "[\\s\\S]*?<CharacteristicNominalId>([0-9]+)<"))
    items[item] = definitions.at(nominal_definition.at(nominal));
  return items;
}

void RejudgeMeasurement(const std::string& block, const std::map<std::string, core::Limits>& items,
                        Rejudged& result) {
  ++result.measurements;
  const std::string id = FirstMatch(block, "id=\"([0-9]+)\"");
  const std::string status = FirstMatch(block, "<CharacteristicStatusEnum>([^<]*)<");
  const std::string characteristic = FirstMatch(block, "name=\"characteristic\" value=\"([^\"]*)\"");
  ++result.statuses[characteristic][status];
  if (block.find("<Value") == std::string::npos) {
    if (status != "INDETERMINATE")
      result.problems.push_back("measurement " + id + ": " + status + " without a value");
    return;
  }
  ++result.with_value;
  const double value_um = std::stod(FirstMatch(block, "<Value [^>]*>([^<]*)<"));
  const double u_um = 2.0 * std::stod(FirstMatch(block, "<Value combinedUncertainty=\"([^\"]*)\""));
  const core::DecisionRule rule =
      core::ParseDecisionRule(FirstMatch(block, "name=\"decision_rule\" value=\"([^\"]*)\""));
  const core::Limits& limits = items.at(FirstMatch(block, "<CharacteristicItemId>([^<]*)<"));
  const char* rejudged = core::ConformityName(core::Judge(value_um, limits, u_um, rule));
  if (status != rejudged) {
    result.problems.push_back("measurement " + id + " (" + characteristic + "): value " +
                              std::to_string(value_um) + " um, U " + std::to_string(u_um) + " um judges " +
                              rejudged + ", status " + status);
  }
}

void RecountStatistics(const std::string& document, Rejudged& result) {
  const std::regex stats(
      "<UserDefinedLinearCharacteristicStats>[\\s\\S]*?</UserDefinedLinearCharacteristicStats>");
  for (auto it = std::sregex_iterator(document.begin(), document.end(), stats); it != std::sregex_iterator();
       ++it) {
    const std::string block = it->str();
    const std::string characteristic = FirstMatch(block, "name=\"characteristic\" value=\"([^\"]*)\"");
    const std::string fails = FirstMatch(block, "<NumberOutOfTolerance>\\s*<Value>([^<]*)<");
    if (fails != std::to_string(result.statuses[characteristic]["FAIL"])) {
      std::string problem = characteristic + ": NumberOutOfTolerance ";
      problem.append(fails)
          .append(", FAIL statuses ")
          .append(std::to_string(result.statuses[characteristic]["FAIL"]));
      result.problems.push_back(std::move(problem));
    }
  }
  if (document.find("name=\"fail_rivets\"") == std::string::npos) return;
  for (const auto& [attribute, status] :
       {std::pair{"fail_rivets", "FAIL"}, {"inconclusive_rivets", "INDETERMINATE"}}) {
    const std::string count =
        FirstMatch(document, std::string("name=\"") + attribute + "\" value=\"([^\"]*)\"");
    if (count != std::to_string(result.statuses["max_abs_height"][status]))
      result.problems.push_back(std::string(attribute) + " " + count + " disagrees with the " + status +
                                " statuses");
  }
}

}  // namespace

Rejudged RejudgeDocument(const std::string& document) {
  Rejudged result;
  const std::map<std::string, core::Limits> items = ItemLimits(document);
  const std::regex block(
      "<UserDefinedLinearCharacteristicMeasurement [\\s\\S]*?</UserDefinedLinearCharacteristicMeasurement>");
  for (auto it = std::sregex_iterator(document.begin(), document.end(), block); it != std::sregex_iterator();
       ++it)
    RejudgeMeasurement(it->str(), items, result);
  RecountStatistics(document, result);
  return result;
}

std::filesystem::path QifSchemaDir() {
  if (const char* dir = std::getenv("RIVET_QIF_SCHEMA_DIR"); dir != nullptr && *dir != '\0') return dir;
  return RIVET_QIF_SCHEMA_DIR;
}

Validation ValidateQif(const std::string& document) {
  const std::filesystem::path schema = QifSchemaDir() / "QIFApplications" / "QIFDocument.xsd";
  if (!std::filesystem::exists(schema)) {
    return {false, "the QIF 3.0 schemas are missing: no " + schema.string() + " (set RIVET_QIF_SCHEMA_DIR)"};
  }
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("rivet-qif-" + std::to_string(::getpid()) + "-" +
                                      std::to_string(reinterpret_cast<std::uintptr_t>(&document)) + ".qif");
  std::ofstream(file, std::ios::binary) << document;
  const std::string command =
      "xmllint --nonet --noout --schema " + Quoted(schema) + " " + Quoted(file) + " 2>&1";
  Validation validation;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    std::array<char, 4096> buffer{};
    std::size_t read = 0;
    while ((read = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
      validation.output.append(buffer.data(), read);
    const int status = ::pclose(pipe);
    validation.valid = status == 0;
    if (status != 0 && validation.output.empty())
      validation.output = "xmllint did not run (is libxml2-utils installed?)";
  } else {
    validation.output = "cannot run xmllint";
  }
  std::filesystem::remove(file);
  return validation;
}

std::string CharacteristicMeasurementOf(const std::string& document, const std::string& result_id,
                                        const std::string& characteristic) {
  const std::regex block(
      "<UserDefinedLinearCharacteristicMeasurement [\\s\\S]*?</UserDefinedLinearCharacteristicMeasurement>");
  for (auto it = std::sregex_iterator(document.begin(), document.end(), block); it != std::sregex_iterator();
       ++it) {
    if (it->str().find("name=\"result_id\" value=\"" + result_id + "\"") != std::string::npos &&
        it->str().find("name=\"characteristic\" value=\"" + characteristic + "\"") != std::string::npos)
      return it->str();
  }
  return {};
}

std::string FirstMatch(const std::string& text, const std::string& pattern) {
  std::smatch match;
  return std::regex_search(text, match, std::regex(pattern)) ? match[1].str() : std::string("(missing)");
}

}  // namespace rivet::qif
