#pragma once
// Export of stored results as QIF 3.0 (ANSI/DMSC Quality Information Framework) documents, for a
// plant's quality system (rivetctl export, clients/cli/export_command.h, also writes them as CSV). Pure: it
// takes the API's messages, as rivetctl fetched them, and returns the text. The documents validate against
// the QIF 3.0 XSDs
// (third_party/qif3/; clients/qif/qif_export_test.cc runs xmllint on every one).
//
// The Results document (QifResultsDocument) of a set of rivets, each at its current status:
//   FileUnits           the linear unit is the micrometre (SI factor 1e-6): every value is um
//   StandardsDefinitions ISO 14253-1 (the decision rule of the verdicts), the FormalStandardId;
//                       ISO 22514-2 (the capability indices cite it)
//   MeasurementResources one MeasurementDevice per (head, calibration version): Name "RH-0001 v3",
//                       SerialNumber the head's, AttributeI1 calibration_version
//   Product             one Part per part number, its ModelNumber the part number
//   Characteristics     QIF has no flushness characteristic, so UserDefinedLinear*; per tolerance
//                       two definitions, each with its nominal (target 0 um, flush):
//                         max |h|      Tolerance MaxValue T only: the one-sided band 0 .. T the
//                                      verdict judges (|h| ends at 0, no limit there)
//                         mean height  Tolerance MinValue -T, MaxValue +T
//                       and per rivet position two items (Name the rivet id, Designator
//                       "PART/RIVET/max_abs_height" or ".../mean_height", AttributeStr part_number
//                       and characteristic)
//   Results             one MeasurementResults per aircraft serial, with its
//                       ThisResultsInstanceQPId (a name-based UUID of the serial and each rivet's
//                       part, id, result id and verdict: the same in a Statistics document of the
//                       same rivets) and an ActualComponent (SerialNumber and AttributeStr
//                       aircraft_serial, part_numbers; status FAIL if a judged characteristic
//                       failed, else UNKNOWN if one is INDETERMINATE, else PASS); per rivet two
//                       UserDefinedLinearCharacteristicMeasurements (AttributeStr characteristic
//                       max_abs_height / mean_height), statuses and values from JudgeRivet below:
//                         Status      PASS / FAIL / INDETERMINATE by the rivet's decision rule
//                         Value       max |h| with combinedUncertainty = U_max / 2, or the mean height
//                                     with U_mean / 2 (U expanded, k = 2); meanError not given
//                         Attributes  result_id, verdict, decision_rule, max_abs_height_um,
//                                     expanded_uncertainty_max_um, mean_height_um,
//                                     expanded_uncertainty_um, tolerance_um, out_of_tolerance_pct,
//                                     device_id, calibration_version, grids, degraded, has_height,
//                                     reason (verdict other than PASS), value_decides_verdict false
//                                     when the judged value is left out
// The Statistics document (QifStatisticsDocument) of a part holds that Results section for the
// part's rivets and a Statistics section: one SimpleStudyResults (status INFORMATIONAL;
// AttributeI1 fail_rivets, inconclusive_rivets from the judged statuses; AttributeStr
// results_qpids) with two UserDefinedLinearCharacteristicStats, each over its measurements with a
// value (MeasuredIds) and NumberOutOfTolerance the count of its FAIL statuses (and AttributeI1
// pass, fail, indeterminate): max |h| (Average, StandardDeviation, Minimum, Maximum of the
// exported values) and the mean height (rivetctl stats' summary, Cp, Cpk, Pp, Ppk citing
// ISO 22514-2, the intervals, sigmas and normality test as attributes).
#include <optional>
#include <string>
#include <vector>

#include <google/protobuf/timestamp.pb.h>

#include "core/conformity/conformity.h"
#include "rivet/v1/quality.pb.h"
#include "rivet/v1/statistics.pb.h"

namespace rivet::qif {

// The two characteristics each rivet exports, judged by core::Judge (core/conformity/conformity.h),
// the one decision rule behind every status and count of the documents:
//   worst  max |h| against 0 .. T (one-sided), U the worst point's: the value the verdict judged,
//          with the verdict as its status; no value where the value alone did not decide the
//          verdict (core::ValueDecidesVerdict) or there is no head, and then INDETERMINATE
//   mean   the mean height against -T .. +T, U the mean's, status by the rule; none without a head
struct JudgedValue {
  std::optional<double> value_um;
  double expanded_uncertainty_um = 0.0;  // k = 2
  core::Conformity status = core::Conformity::kIndeterminate;
};
struct RivetCharacteristics {
  core::DecisionRule rule = core::DecisionRule::kIso14253;
  JudgedValue worst, mean;
};
struct CharacteristicLimits {
  core::Limits worst, mean;
};
CharacteristicLimits LimitsOf(double tolerance_um);
RivetCharacteristics JudgeRivet(const rivet::v1::RivetStatus& status);

// One rivet at its current status, with the part number the status does not carry.
struct Rivet {
  std::string part_number;
  rivet::v1::RivetStatus status;
};

struct DocumentInfo {
  google::protobuf::Timestamp generated_at;
  std::string application;  // e.g. "rivetctl 0.1.0 (rivetd 0.1.0)"
  std::string scope;        // e.g. "aircraft serial MSN0421"
};

// A name-based UUID (RFC 9562 version 8) from the SHA-256 of `content`: a document's QPId is
// that of its body, so it names what the document says (generation time included).
std::string QpidOf(const std::string& content);

std::string QifResultsDocument(const DocumentInfo& info, const std::vector<Rivet>& rivets);
std::string QifStatisticsDocument(const DocumentInfo& info, const rivet::v1::PartStatistics& statistics);

// A gauge R&R study (rivetctl study --qif) as a Statistics document: one GageRandRStudyResults
// (NumberOfAppraisers, NumberOfParts, NumberOfTrials; Status PASS / FAIL / INFORMATIONAL from the
// AIAG verdict ACCEPTABLE / UNACCEPTABLE / CONDITIONAL on %GRR of the total variation) with one
// UserDefinedLinearCharacteristicStats of the mean height whose ValueStats hold EquipmentVariation,
// AppraiserVariation, Interaction (when kept), GageRandR, PartVariation and TotalVariation, each
// the component's standard deviation in um; the shares, ndc, verdicts, MLS intervals and the
// average-and-range method's figures as attributes.
std::string QifGaugeStudyDocument(const DocumentInfo& info, const rivet::v1::GaugeStudy& study);

// The shortest text in fixed notation (xs:decimal has no exponent) that reads back to `value`:
// "12.5", "0.1", "-0.00003". `value` must be finite.
std::string ExactNumber(double value);

}  // namespace rivet::qif
