#include "clients/qif/qif_export.h"

#include <google/protobuf/util/time_util.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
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

const char* CharacteristicStatus(MeasurementResult::Verdict verdict) {
  switch (verdict) {
    case MeasurementResult::PASS: return "PASS";
    case MeasurementResult::FAIL: return "FAIL";
    case MeasurementResult::INCONCLUSIVE: return "INDETERMINATE";
    default: return "UNDEFINED";
  }
}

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
      if (definitions.count(s.tolerance_um()) == 0) {
        const int definition = Next();
        definitions[s.tolerance_um()] = {definition, Next()};
      }
      if (items.try_emplace({r.part_number, s.rivet_id(), s.tolerance_um()}, 0).second) {
        items[{r.part_number, s.rivet_id(), s.tolerance_um()}] = Next();
      }
      if (serials.count(s.aircraft_serial()) == 0) serials[s.aircraft_serial()] = {Next(), Next(), {}};
      serials[s.aircraft_serial()].rivets.push_back(&r);
    }
    for (std::size_t i = 0; i < rivets.size(); ++i) measurement_ids.push_back(Next());
  }

  int Next() { return ++id_max; }

  struct Serial {
    int results_id = 0, component_id = 0;
    std::vector<const Rivet*> rivets;
  };
  int id_max = 0;
  int standard_id = 0;
  int capability_standard_id = 0;  // ISO 22514-2, that the capability indices follow
  std::map<std::pair<std::string, int>, int> devices;                 // (device, version) -> id
  std::map<double, std::pair<int, int>> definitions;                  // tolerance -> (definition, nominal)
  std::map<std::tuple<std::string, std::string, double>, int> items;  // (part, rivet, tolerance)
  std::map<std::string, Serial> serials;
  std::vector<int> measurement_ids;  // of rivets_[i]

  int MeasurementId(const Rivet* rivet) const {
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

void WriteHead(Xml& xml, const DocumentInfo& info, const char* description, const ResultsLayout& layout) {
  xml.Open("Header");
  xml.Open("Application");
  xml.Leaf("Name", info.application);
  xml.Close();
  xml.Leaf("Description", description);
  xml.Leaf("Scope", info.scope);
  xml.Close();
  xml.Open("StandardsDefinitions", Count(2));
  WriteStandard(
      xml, layout.standard_id, "14253-1", "2017",
      "decision rules for verifying conformity with specifications; the tolerance is on the absolute "
      "height of every verified rivet head point relative to the skin");
  WriteStandard(xml, layout.capability_standard_id, "22514-2", "2017",
                "process capability and performance: Pp and Ppk from the overall standard deviation, Cp and "
                "Cpk from the within standard deviation (as AIAG SPC, 2nd ed.)");
  xml.Close();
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

void WriteCharacteristics(Xml& xml, const ResultsLayout& layout) {
  xml.Open("Characteristics");
  xml.Leaf("FormalStandardId", std::to_string(layout.standard_id));
  xml.Open("CharacteristicDefinitions", Count(layout.definitions.size()));
  for (const auto& [tolerance_um, ids] : layout.definitions) {
    xml.Open("UserDefinedLinearCharacteristicDefinition", Attr("id", std::to_string(ids.first)));
    xml.Leaf("Name", "rivet head height, tolerance +-" + ExactNumber(tolerance_um) + " um");
    xml.Open("Tolerance");
    xml.Leaf("MaxValue", ExactNumber(tolerance_um));
    xml.Leaf("MinValue", ExactNumber(-tolerance_um));
    xml.Leaf("DefinedAsLimit", "true");
    xml.Close();
    xml.Leaf("WhatToMeasure",
             "height of the rivet head relative to the skin surface continued under it, + proud; every "
             "verified head point within the tolerance");
    xml.Close();
  }
  xml.Close();
  xml.Open("CharacteristicNominals", Count(layout.definitions.size()));
  for (const auto& [tolerance_um, ids] : layout.definitions) {
    xml.Open("UserDefinedLinearCharacteristicNominal", Attr("id", std::to_string(ids.second)));
    xml.Leaf("CharacteristicDefinitionId", std::to_string(ids.first));
    xml.Leaf("TargetValue", "0");
    xml.Close();
  }
  xml.Close();
  xml.Open("CharacteristicItems", Count(layout.items.size()));
  for (const auto& [key, id] : layout.items) {
    const auto& [part, rivet, tolerance_um] = key;
    xml.Open("UserDefinedLinearCharacteristicItem", Attr("id", std::to_string(id)));
    Attributes attributes;
    attributes.Str("part_number", part);
    attributes.Write(xml);
    xml.Leaf("Name", rivet);
    xml.Open("CharacteristicDesignator");
    xml.Leaf("Designator", part + "/" + rivet);
    xml.Close();
    xml.Leaf("CharacteristicNominalId", std::to_string(layout.definitions.at(tolerance_um).second));
    xml.Close();
  }
  xml.Close();
  xml.Close();
}

void WriteMeasurement(Xml& xml, const ResultsLayout& layout, const Rivet& rivet, int component_id) {
  const RivetStatus& s = rivet.status;
  xml.Open("UserDefinedLinearCharacteristicMeasurement",
           Attr("id", std::to_string(layout.MeasurementId(&rivet))));
  Attributes attributes;
  attributes.Str("result_id", s.result_id());
  attributes.Double("max_abs_height_um", s.max_abs_height_um());
  attributes.Double("expanded_uncertainty_um", s.mean_uncertainty_um());
  attributes.Double("tolerance_um", s.tolerance_um());
  attributes.Double("out_of_tolerance_pct", s.out_of_tolerance_pct());
  attributes.Str("device_id", s.device_id());
  attributes.Integer("calibration_version", s.calibration_version());
  attributes.Str("grids", MeasurementResult::GridUse_Name(s.grids()));
  attributes.Bool("degraded", s.degraded());
  attributes.Bool("has_height", s.has_height());
  if (s.verdict() != MeasurementResult::PASS && !s.reason().empty()) attributes.Str("reason", s.reason());
  attributes.Write(xml);
  xml.Open("Status");
  xml.Leaf("CharacteristicStatusEnum", CharacteristicStatus(s.verdict()));
  xml.Close();
  xml.Leaf("CharacteristicItemId",
           std::to_string(layout.items.at({rivet.part_number, s.rivet_id(), s.tolerance_um()})));
  xml.Leaf("TimeStamp", Time(s.measured_at()));
  xml.Leaf("ActualComponentId", std::to_string(component_id));
  IdList(xml, "MeasurementDeviceIds", {layout.devices.at({s.device_id(), s.calibration_version()})});
  if (s.has_height()) {
    // The standard uncertainty: the stored U is expanded with k = 2.
    xml.Leaf("Value", ExactNumber(s.mean_height_um()),
             Attr("combinedUncertainty", ExactNumber(s.mean_uncertainty_um() / 2.0)));
  }
  xml.Close();
}

const char* InspectionStatus(const std::vector<const Rivet*>& rivets) {
  bool inconclusive = false;
  for (const Rivet* r : rivets) {
    if (r->status.verdict() == MeasurementResult::FAIL) return "FAIL";
    if (r->status.verdict() != MeasurementResult::PASS) inconclusive = true;
  }
  return inconclusive ? "UNKNOWN" : "PASS";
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
    xml.Open("MeasuredCharacteristics");
    xml.Open("CharacteristicMeasurements", Count(group.rivets.size()));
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

void WriteStatistics(Xml& xml, ResultsLayout& layout, const std::vector<Rivet>& rivets,
                     const rivet::v1::PartStatistics& statistics) {
  std::vector<int> results_ids, measured_ids;
  for (const auto& [serial, group] : layout.serials) results_ids.push_back(group.results_id);
  int out_of_tolerance = 0;
  for (const Rivet& r : rivets) {
    if (!r.status.has_height()) continue;
    measured_ids.push_back(layout.MeasurementId(&r));
    if (std::abs(r.status.mean_height_um()) > statistics.tolerance_um()) ++out_of_tolerance;
  }
  const rivet::v1::HeightSummary& height = statistics.mean_height();
  xml.Open("Statistics");
  xml.Open("StatisticalStudiesResults", Count(1));
  xml.Open("SimpleStudyResults", Attr("id", std::to_string(layout.Next())));
  Attributes attributes;
  attributes.Str("part_number", statistics.part_number());
  attributes.Double("tolerance_um", statistics.tolerance_um());
  attributes.Integer("rivets_measured", statistics.rivets_measured());
  attributes.Integer("fail_rivets", statistics.current().fail());
  attributes.Integer("inconclusive_rivets", statistics.current().inconclusive());
  attributes.Integer("degraded_rivets", statistics.degraded_rivets());
  attributes.Write(xml);
  xml.Open("Status");
  xml.Leaf("StatsEvalStatusEnum", "INFORMATIONAL");
  xml.Close();
  xml.Leaf("Name", "part " + statistics.part_number());
  xml.Leaf("Description",
           "mean head heights of the part's rivets at their current status (latest measurement), "
           "against +-" +
               ExactNumber(statistics.tolerance_um()) + " um");
  IdList(xml, "ResultsIds", results_ids);
  xml.Open("CharacteristicsStats", Count(1));
  xml.Open("UserDefinedLinearCharacteristicStats");
  xml.Open("MeasuredIds");
  IdList(xml, "Ids", measured_ids);
  xml.Close();
  xml.Open("Status");
  xml.Leaf("StatsEvalStatusEnum", "INFORMATIONAL");
  xml.Close();
  xml.Open("ValueStats");
  Attributes capability_attributes;
  CapabilityAttributes(capability_attributes, statistics.capability());
  capability_attributes.Write(xml);
  ValueStat(xml, "Average", ExactNumber(height.mean_um()));
  if (height.count() >= 2) ValueStat(xml, "StandardDeviation", ExactNumber(height.stddev_um()));
  ValueStat(xml, "Minimum", ExactNumber(height.min_um()));
  ValueStat(xml, "Maximum", ExactNumber(height.max_um()));
  ValueStat(xml, "NumberOutOfTolerance", std::to_string(out_of_tolerance));
  const rivet::v1::Capability& c = statistics.capability();
  IndexStat(xml, "Cp", c.has_cp(), c.cp(), layout.capability_standard_id);
  IndexStat(xml, "Cpk", c.has_cpk(), c.cpk(), layout.capability_standard_id);
  IndexStat(xml, "Pp", c.has_pp(), c.pp(), layout.capability_standard_id);
  IndexStat(xml, "Ppk", c.has_ppk(), c.ppk(), layout.capability_standard_id);
  xml.Close();
  xml.Close();
  xml.Close();
  xml.Leaf("NumberOfSamples", std::to_string(height.count()));
  xml.Close();
  xml.Close();
  xml.Close();
}

std::string Build(const DocumentInfo& info, const std::vector<Rivet>& rivets,
                  const rivet::v1::PartStatistics* statistics) {
  if (rivets.empty()) throw std::invalid_argument("a QIF results document needs at least one rivet");
  ResultsLayout layout(rivets);
  Xml xml;
  WriteHead(xml, info, statistics ? "rivet head height statistics of one part" : "rivet head height results",
            layout);
  WriteDevices(xml, layout);
  WriteCharacteristics(xml, layout);
  WriteResults(xml, layout, info);
  if (statistics != nullptr) WriteStatistics(xml, layout, rivets, *statistics);
  // The body's elements are children of QIFDocument: one level deeper. Its QPId, first, is
  // the hash of the rest.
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
         Attr("idMax", std::to_string(layout.id_max)) +
         Attr("xsi:schemaLocation", "http://qifstandards.org/xsd/qif3 ../QIFApplications/QIFDocument.xsd") +
         ">\n  <QPId>" + QpidOf(indented) + "</QPId>\n" + indented + "</QIFDocument>\n";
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

std::string QifResultsDocument(const DocumentInfo& info, const std::vector<Rivet>& rivets) {
  return Build(info, rivets, nullptr);
}

std::string QifStatisticsDocument(const DocumentInfo& info, const rivet::v1::PartStatistics& statistics) {
  std::vector<Rivet> rivets;
  for (const RivetStatus& status : statistics.rivets()) rivets.push_back({statistics.part_number(), status});
  return Build(info, rivets, &statistics);
}

}  // namespace rivet::qif
