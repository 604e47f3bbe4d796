#include "clients/qif/qif_validation.h"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>

namespace rivet::qif {
namespace {

std::string Quoted(const std::filesystem::path& path) {
  std::string quoted = "'";
  for (const char c : path.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace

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

std::string CharacteristicMeasurementOf(const std::string& document, const std::string& result_id) {
  const std::regex block(
      "<UserDefinedLinearCharacteristicMeasurement [\\s\\S]*?</UserDefinedLinearCharacteristicMeasurement>");
  for (auto it = std::sregex_iterator(document.begin(), document.end(), block); it != std::sregex_iterator();
       ++it) {
    if (it->str().find("name=\"result_id\" value=\"" + result_id + "\"") != std::string::npos)
      return it->str();
  }
  return {};
}

std::string FirstMatch(const std::string& text, const std::string& pattern) {
  std::smatch match;
  return std::regex_search(text, match, std::regex(pattern)) ? match[1].str() : std::string("(missing)");
}

}  // namespace rivet::qif
