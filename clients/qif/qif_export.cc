#include "clients/qif/qif_export.h"

#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>

#include "clients/report/part_report.h"
#include "core/util/sha256.h"

namespace rivet::qif {
namespace {

using rivet::v1::MeasurementResult;
using rivet::v1::RivetStatus;

// The few lines of XML these documents need: elements with escaped text and attributes, indented.
// (libxml2's writer would do it too, at the price of one more runtime library.) The part
// report's escaper serves: & < > " ' are what XML needs escaped as well.
std::string Escape(const std::string& text) { return report::EscapeHtml(text); }

std::string Attr(const char* name, const std::string& value) {
  return std::string(" ") + name + "=\"" + Escape(value) + "\"";
}

class Xml {
 public:
  void Open(const std::string& tag, const std::string& attributes = {}) {
    Indent();
    text_ += "<" + tag + attributes + ">\n";
    open_.push_back(tag);
  }
  void Close() {
    const std::string tag = open_.back();
    open_.pop_back();
    Indent();
    text_ += "</" + tag + ">\n";
  }
  void Leaf(const std::string& tag, const std::string& content, const std::string& attributes = {}) {
    Indent();
    text_ += "<" + tag + attributes + ">" + Escape(content) + "</" + tag + ">\n";
  }
  void Empty(const std::string& tag, const std::string& attributes) {
    Indent();
    text_ += "<" + tag + attributes + "/>\n";
  }
  const std::string& text() const { return text_; }

 private:
  void Indent() { text_.append(2 * open_.size(), ' '); }
  std::string text_;
  std::vector<std::string> open_;
};

std::string Count(std::size_t n) { return Attr("n", std::to_string(n)); }

std::string Time(const google::protobuf::Timestamp& time) {
  return google::protobuf::util::TimeUtil::ToString(time);
}

// QIF's CharacteristicStatusEnum has PASS, FAIL, INDETERMINATE: core::ConformityName's words.
const char* CharacteristicStatus(core::Conformity conformity) { return core::ConformityName(conformity); }

// An attribute list: <Attributes n="..."> with one AttributeStr / AttributeD1 / AttributeI1 /
// AttributeBool each.
struct Attributes {
  std::vector<std::pair<std::string, std::string>> entries;  // element, its attributes
  void Str(const char* name, const std::string& value) {
    entries.push_back({"AttributeStr", Attr("name", name) + Attr("value", value)});
  }
  void Double(const char* name, double value) {
    if (std::isfinite(value))
      entries.push_back({"AttributeD1", Attr("name", name) + Attr("value", ExactNumber(value))});
  }
  void Integer(const char* name, long long value) {
    entries.push_back({"AttributeI1", Attr("name", name) + Attr("value", std::to_string(value))});
  }
  void Bool(const char* name, bool value) {
    entries.push_back({"AttributeBool", Attr("name", name) + Attr("value", value ? "true" : "false")});
  }
  void Write(Xml& xml) const {
    if (entries.empty()) return;
    xml.Open("Attributes", Count(entries.size()));
    for (const auto& [element, attributes] : entries) xml.Empty(element, attributes);
    xml.Close();
  }
};

void IdList(Xml& xml, const char* tag, const std::vector<int>& ids) {
  xml.Open(tag, Count(ids.size()));
  for (const int id : ids) xml.Leaf("Id", std::to_string(id));
  xml.Close();
}

// Every QIF id of a Results document, assigned before anything is written (the sections refer
// to one another in both directions).
class ResultsLayout {
 public:
  explicit ResultsLayout(const std::vector<Rivet>& rivets) : rivets_(rivets) {
    standard_id = Next();
    capability_standard_id = Next();
    for (const Rivet& r : rivets) {
      const RivetStatus& s = r.status;
      if (devices.try_emplace({s.device_id(), s.calibration_version()}, 0).second) {
        devices[{s.device_id(), s.calibration_version()}] = Next();
      }
      if (parts.count(r.part_number) == 0) parts[r.part_number] = Next();
      if (definitions.count(s.tolerance_um()) == 0) {
        Definitions& d = definitions[s.tolerance_um()];
        d.worst = {Next(), Next()};
        d.mean = {Next(), Next()};
      }
      const std::tuple<std::string, std::string, double> item{r.part_number, s.rivet_id(), s.tolerance_um()};
      if (items.count(item) == 0) items[item] = {Next(), Next()};
      if (serials.count(s.aircraft_serial()) == 0) serials[s.aircraft_serial()] = {Next(), Next(), {}};
      serials[s.aircraft_serial()].rivets.push_back(&r);
    }
    for (std::size_t i = 0; i < rivets.size(); ++i) measurement_ids.push_back({Next(), Next()});
  }

  int Next() { return ++id_max; }

  struct Serial {
    int results_id = 0, component_id = 0;
    std::vector<const Rivet*> rivets;
  };
  // Each rivet has two characteristics: the judged one (max |h| against 0 .. T) and its mean
  // height (against -T .. +T); each of these ids comes in that pair.
  struct Pair {
    int worst = 0, mean = 0;
  };
  struct Definitions {
    std::pair<int, int> worst, mean;  // (definition, nominal)
  };
  int id_max = 0;
  int standard_id = 0;
  int capability_standard_id = 0;                      // ISO 22514-2, that the capability indices follow
  std::map<std::pair<std::string, int>, int> devices;  // (device, version) -> id
  std::map<std::string, int> parts;                    // part number -> Product Part id
  std::map<double, Definitions> definitions;           // by tolerance
  std::map<std::tuple<std::string, std::string, double>, Pair> items;  // (part, rivet, tolerance)
  std::map<std::string, Serial> serials;
  std::vector<Pair> measurement_ids;  // of rivets_[i]

  const Pair& MeasurementId(const Rivet* rivet) const {
    return measurement_ids[static_cast<std::size_t>(rivet - &rivets_[0])];
  }

 private:
  const std::vector<Rivet>& rivets_;
};

void WriteStandard(Xml& xml, int id, const char* designator, const char* year, const char* description) {
  xml.Open("Standard", Attr("id", std::to_string(id)));
  xml.Open("Organization");
  xml.Leaf("StandardsOrganizationEnum", "ISO");
  xml.Close();
  xml.Leaf("Designator", designator);
  xml.Leaf("Year", year);
  xml.Leaf("Description", description);
  xml.Close();
}

void WriteHeader(Xml& xml, const DocumentInfo& info, const std::string& description) {
  xml.Open("Header");
  xml.Open("Application");
  xml.Leaf("Name", info.application);
  xml.Close();
  xml.Leaf("Description", description);
  xml.Leaf("Scope", info.scope);
  xml.Close();
}

// Every value of these documents is in um.
void WriteFileUnits(Xml& xml) {
  xml.Open("FileUnits");
  xml.Open("PrimaryUnits");
  xml.Open("LinearUnit");
  xml.Leaf("SIUnitName", "meter");
  xml.Leaf("UnitName", "um");
  xml.Open("UnitConversion");
  xml.Leaf("Factor", "0.000001");
  xml.Close();
  xml.Close();
  xml.Close();
  xml.Close();
}

void WriteHead(Xml& xml, const DocumentInfo& info, const char* description, const ResultsLayout& layout) {
  WriteHeader(xml, info, description);
  xml.Open("StandardsDefinitions", Count(2));
  WriteStandard(
      xml, layout.standard_id, "14253-1", "2017",
      "decision rules for verifying conformity with specifications; the tolerance is on the absolute "
      "height of every verified rivet head point relative to the skin");
  WriteStandard(xml, layout.capability_standard_id, "22514-2", "2017",
                "process capability and performance: Pp and Ppk from the overall standard deviation, Cp and "
                "Cpk from the within standard deviation (as AIAG SPC, 2nd ed.)");
  xml.Close();
  WriteFileUnits(xml);
}

void WriteDevices(Xml& xml, const ResultsLayout& layout) {
  xml.Open("MeasurementResources");
  xml.Open("MeasurementDevices", Count(layout.devices.size()));
  for (const auto& [key, id] : layout.devices) {
    const auto& [device, version] = key;
    xml.Open("MeasurementDevice", Attr("id", std::to_string(id)));
    xml.Leaf("Name", device + " v" + std::to_string(version));
    xml.Leaf("Description",
             "optical rivet-inspection head " + device + ", calibration version " + std::to_string(version));
    xml.Leaf("SerialNumber", device);
    Attributes attributes;
    attributes.Integer("calibration_version", version);
    attributes.Write(xml);
    xml.Close();
  }
  xml.Close();
  xml.Close();
}

void WriteProduct(Xml& xml, const ResultsLayout& layout) {
  xml.Open("Product");
  xml.Open("PartSet", Count(layout.parts.size()));
  for (const auto& [part_number, id] : layout.parts) {
    xml.Open("Part", Attr("id", std::to_string(id)));
    xml.Leaf("ModelNumber", part_number);  // the aircraft part number, e.g. D5347001-200
    xml.Close();
  }
  xml.Close();
  xml.Close();
}

void WriteDefinition(Xml& xml, int id, const std::string& name, const std::optional<double>& min_um,
                     double max_um, const char* what) {
  xml.Open("UserDefinedLinearCharacteristicDefinition", Attr("id", std::to_string(id)));
  xml.Leaf("Name", name);
  xml.Open("Tolerance");
  xml.Leaf("MaxValue", ExactNumber(max_um));
  if (min_um) xml.Leaf("MinValue", ExactNumber(*min_um));
  xml.Leaf("DefinedAsLimit", "true");
  xml.Close();
  xml.Leaf("WhatToMeasure", what);
  xml.Close();
}

void WriteNominal(Xml& xml, const std::pair<int, int>& ids) {
  xml.Open("UserDefinedLinearCharacteristicNominal", Attr("id", std::to_string(ids.second)));
  xml.Leaf("CharacteristicDefinitionId", std::to_string(ids.first));
  xml.Leaf("TargetValue", "0");
  xml.Close();
}

void WriteItem(Xml& xml, int id, const std::string& part, const std::string& rivet,
               const char* characteristic, int nominal_id) {
  xml.Open("UserDefinedLinearCharacteristicItem", Attr("id", std::to_string(id)));
  Attributes attributes;
  attributes.Str("part_number", part);
  attributes.Str("characteristic", characteristic);
  attributes.Write(xml);
  xml.Leaf("Name", rivet);
  xml.Open("CharacteristicDesignator");
  xml.Leaf("Designator", part + "/" + rivet + "/" + characteristic);
  xml.Close();
  xml.Leaf("CharacteristicNominalId", std::to_string(nominal_id));
  xml.Close();
}

void WriteCharacteristics(Xml& xml, const ResultsLayout& layout) {
  xml.Open("Characteristics");
  xml.Leaf("FormalStandardId", std::to_string(layout.standard_id));
  xml.Open("CharacteristicDefinitions", Count(2 * layout.definitions.size()));
  for (const auto& [tolerance_um, ids] : layout.definitions) {
    const CharacteristicLimits limits = LimitsOf(tolerance_um);
    WriteDefinition(xml, ids.worst.first,
                    "rivet head max |h|, tolerance 0 .. " + ExactNumber(tolerance_um) + " um",
                    limits.worst.lower_um, limits.worst.upper_um,
                    "the largest absolute height of a verified rivet head point relative to the skin surface "
                    "continued under it: the value the verdict judges; one-sided, |h| ends at 0");
    WriteDefinition(
        xml, ids.mean.first, "rivet head mean height, tolerance +-" + ExactNumber(tolerance_um) + " um",
        limits.mean.lower_um, limits.mean.upper_um,
        "area-mean height of the rivet head relative to the skin surface continued under it, + proud");
  }
  xml.Close();
  xml.Open("CharacteristicNominals", Count(2 * layout.definitions.size()));
  for (const auto& [tolerance_um, ids] : layout.definitions) {
    WriteNominal(xml, ids.worst);
    WriteNominal(xml, ids.mean);
  }
  xml.Close();
  xml.Open("CharacteristicItems", Count(2 * layout.items.size()));
  for (const auto& [key, ids] : layout.items) {
    const auto& [part, rivet, tolerance_um] = key;
    const ResultsLayout::Definitions& definitions = layout.definitions.at(tolerance_um);
    WriteItem(xml, ids.worst, part, rivet, "max_abs_height", definitions.worst.second);
    WriteItem(xml, ids.mean, part, rivet, "mean_height", definitions.mean.second);
  }
  xml.Close();
  xml.Close();
}

// One characteristic measurement: its status, and its value with the standard uncertainty
// (U / 2: U is expanded with k = 2) when it has one.
void WriteCharacteristicMeasurement(Xml& xml, int id, const Attributes& attributes, const JudgedValue& judged,
                                    int item_id, const RivetStatus& s, int component_id, int device_id) {
  xml.Open("UserDefinedLinearCharacteristicMeasurement", Attr("id", std::to_string(id)));
  attributes.Write(xml);
  xml.Open("Status");
  xml.Leaf("CharacteristicStatusEnum", CharacteristicStatus(judged.status));
  xml.Close();
  xml.Leaf("CharacteristicItemId", std::to_string(item_id));
  xml.Leaf("TimeStamp", Time(s.measured_at()));
  xml.Leaf("ActualComponentId", std::to_string(component_id));
  IdList(xml, "MeasurementDeviceIds", {device_id});
  if (judged.value_um) {
    xml.Leaf("Value", ExactNumber(*judged.value_um),
             Attr("combinedUncertainty", ExactNumber(judged.expanded_uncertainty_um / 2.0)));
  }
  xml.Close();
}

void WriteMeasurement(Xml& xml, const ResultsLayout& layout, const Rivet& rivet, int component_id) {
  const RivetStatus& s = rivet.status;
  const RivetCharacteristics judged = JudgeRivet(s);
  Attributes attributes;
  attributes.Str("result_id", s.result_id());
  attributes.Str("verdict", MeasurementResult::Verdict_Name(s.verdict()));
  attributes.Str("decision_rule", core::DecisionRuleName(judged.rule));
  attributes.Double("max_abs_height_um", s.max_abs_height_um());
  attributes.Double("expanded_uncertainty_max_um", s.max_uncertainty_um());
  attributes.Double("mean_height_um", s.mean_height_um());
  attributes.Double("expanded_uncertainty_um", s.mean_uncertainty_um());
  attributes.Double("tolerance_um", s.tolerance_um());
  attributes.Double("out_of_tolerance_pct", s.out_of_tolerance_pct());
  attributes.Str("device_id", s.device_id());
  attributes.Integer("calibration_version", s.calibration_version());
  attributes.Str("grids", MeasurementResult::GridUse_Name(s.grids()));
  attributes.Bool("degraded", s.degraded());
  attributes.Bool("has_height", s.has_height());
  if (s.verdict() != MeasurementResult::PASS && !s.reason().empty()) attributes.Str("reason", s.reason());
  const ResultsLayout::Pair& ids = layout.MeasurementId(&rivet);
  const ResultsLayout::Pair& items = layout.items.at({rivet.part_number, s.rivet_id(), s.tolerance_um()});
  const int device_id = layout.devices.at({s.device_id(), s.calibration_version()});
  Attributes worst = attributes;
  worst.Str("characteristic", "max_abs_height");
  // Not decided by the value alone (e.g. the fitted head reaches beyond the measured points):
  // no value is given, and the status says the rivet's verdict.
  if (!judged.worst.value_um && s.has_height()) worst.Bool("value_decides_verdict", false);
  WriteCharacteristicMeasurement(xml, ids.worst, worst, judged.worst, items.worst, s, component_id,
                                 device_id);
  Attributes mean = attributes;
  mean.Str("characteristic", "mean_height");
  WriteCharacteristicMeasurement(xml, ids.mean, mean, judged.mean, items.mean, s, component_id, device_id);
}

// From the judged characteristics' statuses (the same as the verdicts: JudgeRivet).
const char* InspectionStatus(const std::vector<const Rivet*>& rivets) {
  bool indeterminate = false;
  for (const Rivet* r : rivets) {
    const core::Conformity status = JudgeRivet(r->status).worst.status;
    if (status == core::Conformity::kFail) return "FAIL";
    if (status == core::Conformity::kIndeterminate) indeterminate = true;
  }
  return indeterminate ? "UNKNOWN" : "PASS";
}

// The name-based id of one aircraft's results (part, rivet, result id and verdict of each): the
// same rivets give the same ThisResultsInstanceQPId in a Results and a Statistics document, so
// that a consumer can tie them together; a new measurement gives a new one.
std::string ResultsInstanceQpid(const std::string& serial, const std::vector<const Rivet*>& rivets) {
  std::string content = "rivetd measurement results of aircraft " + serial + "\n";
  for (const Rivet* r : rivets) {
    content += r->part_number + "/" + r->status.rivet_id() + " " + r->status.result_id() + " " +
               MeasurementResult::Verdict_Name(r->status.verdict()) + "\n";
  }
  return QpidOf(content);
}

void WriteResults(Xml& xml, const ResultsLayout& layout, const DocumentInfo& info) {
  xml.Open("Results");
  xml.Open("MeasurementResultsSet", Count(layout.serials.size()));
  for (const auto& [serial, group] : layout.serials) {
    xml.Open("MeasurementResults", Attr("id", std::to_string(group.results_id)));
    google::protobuf::Timestamp first = group.rivets.front()->status.measured_at(), last = first;
    for (const Rivet* r : group.rivets) {
      if (r->status.measured_at().seconds() < first.seconds() ||
          (r->status.measured_at().seconds() == first.seconds() &&
           r->status.measured_at().nanos() < first.nanos()))
        first = r->status.measured_at();
      if (r->status.measured_at().seconds() > last.seconds() ||
          (r->status.measured_at().seconds() == last.seconds() &&
           r->status.measured_at().nanos() > last.nanos()))
        last = r->status.measured_at();
    }
    xml.Open("InspectionTraceability");
    xml.Leaf("InspectionStart", Time(first));
    xml.Leaf("InspectionEnd", Time(last));
    xml.Leaf("ReportPreparationDate", Time(info.generated_at));
    xml.Close();
    xml.Leaf("ThisResultsInstanceQPId", ResultsInstanceQpid(serial, group.rivets));
    xml.Open("MeasuredCharacteristics");
    xml.Open("CharacteristicMeasurements", Count(2 * group.rivets.size()));
    for (const Rivet* r : group.rivets) WriteMeasurement(xml, layout, *r, group.component_id);
    xml.Close();
    xml.Close();
    xml.Open("InspectionStatus");
    xml.Leaf("InspectionStatusEnum", InspectionStatus(group.rivets));
    xml.Close();
    IdList(xml, "ActualComponentIds", {group.component_id});
    xml.Close();
  }
  xml.Close();
  xml.Open("ActualComponentSets", Count(1));
  xml.Open("ActualComponentSet", Count(layout.serials.size()));
  for (const auto& [serial, group] : layout.serials) {
    xml.Open("ActualComponent", Attr("id", std::to_string(group.component_id)));
    Attributes attributes;
    std::set<std::string> part_numbers;
    for (const Rivet* r : group.rivets) part_numbers.insert(r->part_number);
    std::string parts;
    for (const std::string& part : part_numbers) {
      if (!parts.empty()) parts += ' ';
      parts += part;
    }
    attributes.Str("aircraft_serial", serial);
    attributes.Str("part_numbers", parts);  // the Product's parts measured on this aircraft
    attributes.Write(xml);
    xml.Leaf("SerialNumber", serial);
    xml.Open("Status");
    xml.Leaf("InspectionStatusEnum", InspectionStatus(group.rivets));
    xml.Close();
    xml.Close();
  }
  xml.Close();
  xml.Close();
  xml.Close();
}

void ValueStat(Xml& xml, const char* tag, const std::string& value) {
  xml.Open(tag);
  xml.Leaf("Value", value);
  xml.Close();
}

// <Pp>, <Ppk>, <Cp>, <Cpk>, each under its own element, citing the standard that defines it.
void IndexStat(Xml& xml, const char* tag, bool defined, const rivet::v1::CapabilityIndex& index,
               int standard_id) {
  if (!defined) return;
  xml.Open(tag);
  xml.Leaf("StandardId", std::to_string(standard_id));
  xml.Leaf("Value", ExactNumber(index.value()));
  xml.Close();
}

// What QIF has no element for: the intervals, the sigmas and the normality test behind the
// indices, as attributes of the ValueStats that holds them.
void CapabilityAttributes(Attributes& attributes, const rivet::v1::Capability& c) {
  attributes.Integer("capability_sample_size", c.sample_size());
  attributes.Double("confidence_level", c.confidence_level());
  for (const auto& [name, defined, index] : {std::tuple{"pp", c.has_pp(), &c.pp()},
                                             {"ppk", c.has_ppk(), &c.ppk()},
                                             {"cp", c.has_cp(), &c.cp()},
                                             {"cpk", c.has_cpk(), &c.cpk()}}) {
    if (!defined) continue;
    attributes.Double((std::string(name) + "_lower").c_str(), index->lower());
    attributes.Double((std::string(name) + "_upper").c_str(), index->upper());
  }
  attributes.Double("overall_sigma_um", c.overall_sigma_um());
  attributes.Double("within_sigma_um", c.within_sigma_um());
  attributes.Str("within_sigma_method", rivet::v1::Capability::WithinMethod_Name(c.within_method()));
  attributes.Double("within_degrees_of_freedom", c.within_degrees_of_freedom());
  if (c.has_normality()) {
    attributes.Double("anderson_darling_a_squared", c.normality().a_squared());
    attributes.Double("anderson_darling_p_value", c.normality().p_value());
  }
  attributes.Bool("normality_rejected", c.normality_rejected());
  attributes.Bool("capability_meaningful", c.meaningful());
  if (!c.note().empty()) attributes.Str("capability_note", c.note());
}

// Statuses of one characteristic over the rivets, counted from the same JudgeRivet that set them.
struct StatusCounts {
  int pass = 0, fail = 0, indeterminate = 0;
  void Add(core::Conformity status) {
    (status == core::Conformity::kPass   ? pass
     : status == core::Conformity::kFail ? fail
                                         : indeterminate) += 1;
  }
};

void StatsHead(Xml& xml, const std::vector<int>& measured_ids) {
  xml.Open("UserDefinedLinearCharacteristicStats");
  xml.Open("MeasuredIds");
  IdList(xml, "Ids", measured_ids);
  xml.Close();
  xml.Open("Status");
  xml.Leaf("StatsEvalStatusEnum", "INFORMATIONAL");
  xml.Close();
}

void CountAttributes(Attributes& attributes, const char* characteristic, const StatusCounts& counts) {
  attributes.Str("characteristic", characteristic);
  attributes.Integer("pass", counts.pass);
  attributes.Integer("fail", counts.fail);
  attributes.Integer("indeterminate", counts.indeterminate);
}

// The judged characteristic over the rivets with a judged value: its summary (computed here, on
// the exported values) and NumberOutOfTolerance, the FAIL statuses.
void WriteWorstStats(Xml& xml, const std::vector<int>& ids, const std::vector<double>& values_um,
                     const StatusCounts& counts) {
  StatsHead(xml, ids);
  xml.Open("ValueStats");
  Attributes attributes;
  CountAttributes(attributes, "max_abs_height", counts);
  attributes.Write(xml);
  if (!values_um.empty()) {
    double sum = 0.0, squares = 0.0;
    for (const double v : values_um) sum += v;
    const double mean = sum / static_cast<double>(values_um.size());
    for (const double v : values_um) squares += (v - mean) * (v - mean);
    ValueStat(xml, "Average", ExactNumber(mean));
    if (values_um.size() >= 2)
      ValueStat(xml, "StandardDeviation", ExactNumber(std::sqrt(squares / (values_um.size() - 1.0))));
    ValueStat(xml, "Minimum", ExactNumber(*std::min_element(values_um.begin(), values_um.end())));
    ValueStat(xml, "Maximum", ExactNumber(*std::max_element(values_um.begin(), values_um.end())));
  }
  ValueStat(xml, "NumberOutOfTolerance", std::to_string(counts.fail));
  xml.Close();
  xml.Close();
}

// The mean height over the rivets with a head: rivetctl stats' summary and capability, and
// NumberOutOfTolerance, the FAIL statuses of the mean-height characteristic.
void WriteMeanStats(Xml& xml, const ResultsLayout& layout, const std::vector<int>& ids,
                    const StatusCounts& counts, const rivet::v1::PartStatistics& statistics) {
  const rivet::v1::HeightSummary& height = statistics.mean_height();
  StatsHead(xml, ids);
  xml.Open("ValueStats");
  Attributes attributes;
  CountAttributes(attributes, "mean_height", counts);
  CapabilityAttributes(attributes, statistics.capability());
  attributes.Write(xml);
  ValueStat(xml, "Average", ExactNumber(height.mean_um()));
  if (height.count() >= 2) ValueStat(xml, "StandardDeviation", ExactNumber(height.stddev_um()));
  ValueStat(xml, "Minimum", ExactNumber(height.min_um()));
  ValueStat(xml, "Maximum", ExactNumber(height.max_um()));
  ValueStat(xml, "NumberOutOfTolerance", std::to_string(counts.fail));
  const rivet::v1::Capability& c = statistics.capability();
  IndexStat(xml, "Cp", c.has_cp(), c.cp(), layout.capability_standard_id);
  IndexStat(xml, "Cpk", c.has_cpk(), c.cpk(), layout.capability_standard_id);
  IndexStat(xml, "Pp", c.has_pp(), c.pp(), layout.capability_standard_id);
  IndexStat(xml, "Ppk", c.has_ppk(), c.ppk(), layout.capability_standard_id);
  xml.Close();
  xml.Close();
}

void WriteStatistics(Xml& xml, ResultsLayout& layout, const std::vector<Rivet>& rivets,
                     const rivet::v1::PartStatistics& statistics) {
  std::vector<int> results_ids, worst_ids, mean_ids;
  std::string results_qpids;
  for (const auto& [serial, group] : layout.serials) {
    results_ids.push_back(group.results_id);
    if (!results_qpids.empty()) results_qpids += ' ';
    results_qpids += ResultsInstanceQpid(serial, group.rivets);
  }
  StatusCounts worst_counts, mean_counts;
  std::vector<double> worst_values_um;
  for (const Rivet& r : rivets) {
    const RivetCharacteristics judged = JudgeRivet(r.status);
    worst_counts.Add(judged.worst.status);
    mean_counts.Add(judged.mean.status);
    if (judged.worst.value_um) {
      worst_ids.push_back(layout.MeasurementId(&r).worst);
      worst_values_um.push_back(*judged.worst.value_um);
    }
    if (judged.mean.value_um) mean_ids.push_back(layout.MeasurementId(&r).mean);
  }
  xml.Open("Statistics");
  xml.Open("StatisticalStudiesResults", Count(1));
  xml.Open("SimpleStudyResults", Attr("id", std::to_string(layout.Next())));
  Attributes attributes;
  attributes.Str("part_number", statistics.part_number());
  attributes.Double("tolerance_um", statistics.tolerance_um());
  attributes.Integer("rivets_measured", statistics.rivets_measured());
  attributes.Integer("fail_rivets", worst_counts.fail);  // the judged characteristic's FAIL statuses
  attributes.Integer("inconclusive_rivets", worst_counts.indeterminate);
  attributes.Integer("degraded_rivets", statistics.degraded_rivets());
  attributes.Str("results_qpids", results_qpids);  // ThisResultsInstanceQPId of each MeasurementResults
  attributes.Write(xml);
  xml.Open("Status");
  xml.Leaf("StatsEvalStatusEnum", "INFORMATIONAL");
  xml.Close();
  xml.Leaf("Name", "part " + statistics.part_number());
  xml.Leaf("Description",
           "the part's rivets at their current status (latest measurement): max |h| against 0 .. " +
               ExactNumber(statistics.tolerance_um()) + " um (judged) and the mean height against +-" +
               ExactNumber(statistics.tolerance_um()) + " um");
  IdList(xml, "ResultsIds", results_ids);
  xml.Open("CharacteristicsStats", Count(2));
  WriteWorstStats(xml, worst_ids, worst_values_um, worst_counts);
  WriteMeanStats(xml, layout, mean_ids, mean_counts, statistics);
  xml.Close();
  xml.Leaf("NumberOfSamples", std::to_string(statistics.rivets_measured()));
  xml.Close();
  xml.Close();
  xml.Close();
}

// The body's elements are children of QIFDocument: one level deeper. Its QPId, first, is the
// hash of the rest.
std::string Document(const Xml& xml, int id_max) {
  std::string indented;
  const std::string& text = xml.text();
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = text.find('\n', start);
    indented += "  " + text.substr(start, end - start + 1);
    start = end + 1;
  }
  return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n") + "<QIFDocument" +
         Attr("xmlns", "http://qifstandards.org/xsd/qif3") +
         Attr("xmlns:xsi", "http://www.w3.org/2001/XMLSchema-instance") + Attr("versionQIF", "3.0.0") +
         Attr("idMax", std::to_string(id_max)) +
         Attr("xsi:schemaLocation", "http://qifstandards.org/xsd/qif3 ../QIFApplications/QIFDocument.xsd") +
         ">\n  <QPId>" + QpidOf(indented) + "</QPId>\n" + indented + "</QIFDocument>\n";
}

std::string Build(const DocumentInfo& info, const std::vector<Rivet>& rivets,
                  const rivet::v1::PartStatistics* statistics) {
  if (rivets.empty()) throw std::invalid_argument("a QIF results document needs at least one rivet");
  ResultsLayout layout(rivets);
  Xml xml;
  WriteHead(xml, info, statistics ? "rivet head height statistics of one part" : "rivet head height results",
            layout);
  WriteDevices(xml, layout);
  WriteProduct(xml, layout);
  WriteCharacteristics(xml, layout);
  WriteResults(xml, layout, info);
  if (statistics != nullptr) WriteStatistics(xml, layout, rivets, *statistics);
  return Document(xml, layout.id_max);
}

// A study's component as QIF's StatsMeasuredDecimalType: its standard deviation, um.
void ComponentStat(Xml& xml, const char* tag, const rivet::v1::GaugeComponent& component) {
  ValueStat(xml, tag, ExactNumber(component.sd_um()));
}

// What QIF has no element for, as attributes: the shares, ndc, the verdicts, the MLS intervals
// and the AIAG average-and-range method's figures beside the ANOVA's.
void GaugeAttributes(Attributes& a, const rivet::v1::GaugeStudy& s) {
  a.Str("method", "ANOVA (AIAG MSA 4th ed.)");
  a.Double("study_variation_multiplier", s.study_variation_multiplier());
  a.Double("percent_ev", s.repeatability().percent_total_variation());
  a.Double("percent_av", s.reproducibility().percent_total_variation());
  a.Double("percent_grr", s.grr().percent_total_variation());
  a.Double("percent_pv", s.part().percent_total_variation());
  if (s.grr().has_percent_tolerance()) a.Double("percent_grr_tolerance", s.grr().percent_tolerance());
  a.Integer("ndc", s.distinct_categories());
  a.Str("verdict", rivet::v1::GaugeVerdict_Name(s.verdict()));
  if (s.grr().has_percent_tolerance())
    a.Str("verdict_tolerance", rivet::v1::GaugeVerdict_Name(s.verdict_tolerance()));
  if (s.has_intervals()) {
    const rivet::v1::GaugeIntervals& i = s.intervals();
    a.Double("confidence_level", i.confidence_level());
    a.Double("grr_sd_lower_um", std::sqrt(i.grr_variance_um2().lower()));
    a.Double("grr_sd_upper_um", std::sqrt(i.grr_variance_um2().upper()));
    a.Double("percent_grr_lower", i.percent_grr().lower());
    a.Double("percent_grr_upper", i.percent_grr().upper());
    a.Double("ndc_ratio_lower", i.ndc_ratio().lower());
    a.Double("ndc_ratio_upper", i.ndc_ratio().upper());
  }
  if (s.has_range_method()) {
    const rivet::v1::GaugeRangeMethod& r = s.range_method();
    a.Double("range_method_ev_um", r.repeatability().sd_um());
    a.Double("range_method_av_um", r.reproducibility().sd_um());
    a.Double("range_method_grr_um", r.grr().sd_um());
    a.Double("range_method_pv_um", r.part().sd_um());
    a.Double("range_method_percent_grr", r.grr().percent_total_variation());
    a.Integer("range_method_ndc", r.distinct_categories());
  }
}

// QIF's status of the study: the AIAG verdict on %GRR of the total variation, CONDITIONAL (10 to
// 30 %, a matter of the application) as INFORMATIONAL.
const char* GaugeStatus(rivet::v1::GaugeVerdict verdict) {
  switch (verdict) {
    case rivet::v1::ACCEPTABLE: return "PASS";
    case rivet::v1::UNACCEPTABLE: return "FAIL";
    default: return "INFORMATIONAL";
  }
}

void WriteGaugeStats(Xml& xml, const rivet::v1::GaugeStudy& s) {
  xml.Open("CharacteristicsStats", Count(1));
  xml.Open("UserDefinedLinearCharacteristicStats");
  xml.Open("Status");
  xml.Leaf("StatsEvalStatusEnum", GaugeStatus(s.verdict()));
  xml.Close();
  xml.Open("ValueStats");
  Attributes attributes;
  attributes.Str("characteristic", "mean_height");
  GaugeAttributes(attributes, s);
  attributes.Write(xml);
  ComponentStat(xml, "EquipmentVariation", s.repeatability());
  ComponentStat(xml, "AppraiserVariation", s.reproducibility());
  if (!s.interaction_pooled()) ComponentStat(xml, "Interaction", s.interaction());
  ComponentStat(xml, "GageRandR", s.grr());
  ComponentStat(xml, "PartVariation", s.part());
  ComponentStat(xml, "TotalVariation", s.total());
  xml.Close();
  xml.Close();
  xml.Close();
}

}  // namespace

std::string ExactNumber(double value) {
  if (!std::isfinite(value)) throw std::invalid_argument("a QIF number must be finite");
  char text[400];
  const auto [end, error] = std::to_chars(text, text + sizeof(text), value, std::chars_format::fixed);
  if (error != std::errc()) throw std::invalid_argument("number cannot be written");
  std::string number(text, end);
  return number == "-0" ? "0" : number;
}

std::string QpidOf(const std::string& content) {
  std::string hex = core::Sha256Hex(std::string_view(content)).substr(0, 32);
  hex[12] = '8';  // RFC 9562 version 8: name-based, custom hash
  hex[16] = "89ab"[std::stoi(hex.substr(16, 1), nullptr, 16) & 3];  // the RFC variant
  return hex.substr(0, 8) + "-" + hex.substr(8, 4) + "-" + hex.substr(12, 4) + "-" + hex.substr(16, 4) + "-" +
         hex.substr(20, 12);
}

CharacteristicLimits LimitsOf(double tolerance_um) {
  return {{std::nullopt, tolerance_um}, {-tolerance_um, tolerance_um}};
}

RivetCharacteristics JudgeRivet(const RivetStatus& s) {
  RivetCharacteristics judged;
  judged.rule =
      s.decision_rule().empty() ? core::DecisionRule::kIso14253 : core::ParseDecisionRule(s.decision_rule());
  const CharacteristicLimits limits = LimitsOf(s.tolerance_um());
  const core::Verdict verdict = s.verdict() == MeasurementResult::PASS   ? core::Verdict::kPass
                                : s.verdict() == MeasurementResult::FAIL ? core::Verdict::kFail
                                                                         : core::Verdict::kInconclusive;
  judged.worst.expanded_uncertainty_um = s.max_uncertainty_um();
  judged.worst.status = core::VerdictConformity(verdict);
  if (s.has_height() && core::ValueDecidesVerdict(verdict, s.max_abs_height_um(), s.tolerance_um(),
                                                  s.max_uncertainty_um(), judged.rule)) {
    judged.worst.value_um = s.max_abs_height_um();
  }
  judged.mean.expanded_uncertainty_um = s.mean_uncertainty_um();
  judged.mean.status = core::Conformity::kIndeterminate;  // no head: nothing to judge
  if (s.has_height()) {
    judged.mean.value_um = s.mean_height_um();
    judged.mean.status = core::Judge(s.mean_height_um(), limits.mean, s.mean_uncertainty_um(), judged.rule);
  }
  return judged;
}

std::string QifResultsDocument(const DocumentInfo& info, const std::vector<Rivet>& rivets) {
  return Build(info, rivets, nullptr);
}

std::string QifStatisticsDocument(const DocumentInfo& info, const rivet::v1::PartStatistics& statistics) {
  std::vector<Rivet> rivets;
  for (const RivetStatus& status : statistics.rivets()) rivets.push_back({statistics.part_number(), status});
  return Build(info, rivets, &statistics);
}

std::string QifGaugeStudyDocument(const DocumentInfo& info, const rivet::v1::GaugeStudy& study) {
  Xml xml;
  WriteHeader(xml, info, "gauge R&R study of the rivet head's mean height");
  WriteFileUnits(xml);
  xml.Open("Statistics");
  xml.Open("StatisticalStudiesResults", Count(1));
  xml.Open("GageRandRStudyResults", Attr("id", "1"));
  Attributes attributes;
  attributes.Str("study_id", study.study_id());
  attributes.Double("tolerance_width_um", study.tolerance_width_um());
  attributes.Double("interaction_pool_alpha", study.interaction_pool_alpha());
  attributes.Bool("interaction_pooled", study.interaction_pooled());
  attributes.Write(xml);
  xml.Open("Status");
  xml.Leaf("StatsEvalStatusEnum", GaugeStatus(study.verdict()));
  xml.Close();
  xml.Leaf("Name", "gauge R&R study " + study.study_id());
  xml.Leaf("Description",
           "crossed study, each value the standard deviation of its component in um (AIAG EV, AV, "
           "GRR, PV, TV); AV includes the part x appraiser interaction when it is kept");
  WriteGaugeStats(xml, study);
  xml.Leaf("NumberOfAppraisers", std::to_string(study.appraisers()));
  xml.Leaf("NumberOfParts", std::to_string(study.parts()));
  xml.Leaf("NumberOfTrials", std::to_string(study.trials()));
  xml.Close();
  xml.Close();
  xml.Close();
  return Document(xml, 1);
}

}  // namespace rivet::qif
