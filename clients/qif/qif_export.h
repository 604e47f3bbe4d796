#pragma once
// Export of stored results as QIF 3.0 (ANSI/DMSC Quality Information Framework) documents, for a
// plant's quality system (rivetctl export, clients/cli/export_command.h, also writes them as CSV). Pure: it
// takes the API's messages, as rivetctl fetched them, and returns the text. The documents validate against
// the QIF 3.0 XSDs
// (third_party/qif3/; clients/qif/qif_export_test.cc runs xmllint on every one).
//
// The Results document (QifResultsDocument) of a set of rivets, each at its current status:
//   FileUnits           the linear unit is the micrometre (SI factor 1e-6): every value is um
//   StandardsDefinitions ISO 14253-1 (the decision rule of the verdicts), the FormalStandardId
//   MeasurementResources one MeasurementDevice per (head, calibration version): Name "RH-0001 v3",
//                       SerialNumber the head's, AttributeI1 calibration_version
//   Characteristics     QIF has no flushness characteristic, so UserDefinedLinear*: one
//                       definition per tolerance (Tolerance MinValue -T, MaxValue +T, limits),
//                       one nominal (target 0 um, flush) each, one item per rivet position
//                       (Name the rivet id, Designator "PART/RIVET", AttributeStr part_number)
//   Results             one MeasurementResults per aircraft serial (ActualComponent with its
//                       SerialNumber and status: FAIL if a rivet failed, else UNKNOWN if one was
//                       inconclusive, else PASS), InspectionStart/End the first and last time;
//                       each rivet one UserDefinedLinearCharacteristicMeasurement:
//                         Status      PASS / FAIL / INDETERMINATE (INCONCLUSIVE)
//                         TimeStamp   when it was measured
//                         MeasurementDeviceIds  its head and calibration version
//                         Value       the mean head height, combinedUncertainty = U / 2 (U is the
//                                     expanded uncertainty, k = 2); no Value without a head.
//                                     meanError is not given: no systematic error is assigned
//                         Attributes  result_id, max_abs_height_um (the largest |h| of a verified
//                                     head point, what the verdict is about),
//                                     expanded_uncertainty_um (U, k = 2), tolerance_um,
//                                     out_of_tolerance_pct, device_id, calibration_version, grids,
//                                     degraded, has_height, reason (for a verdict other than PASS)
// The Statistics document (QifStatisticsDocument) of a part holds that Results section for the
// part's rivets and a Statistics section: one SimpleStudyResults (status INFORMATIONAL) whose
// UserDefinedLinearCharacteristicStats covers the rivets with a height (MeasuredIds), ValueStats
// Average, StandardDeviation, Minimum, Maximum (rivetctl stats' mean height summary),
// NumberOutOfTolerance (rivets whose mean height is beyond +-T; a FAIL is about any head point
// and is counted in the study's AttributeI1 fail_rivets) and Cp, Cpk (when stats has them).
#include <string>
#include <vector>

#include <google/protobuf/timestamp.pb.h>

#include "rivet/v1/statistics.pb.h"

namespace rivet::qif {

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

// The shortest text in fixed notation (xs:decimal has no exponent) that reads back to `value`:
// "12.5", "0.1", "-0.00003". `value` must be finite.
std::string ExactNumber(double value);

}  // namespace rivet::qif
