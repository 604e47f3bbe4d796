#pragma once
// Validation of a QIF document against the QIF 3.0 schemas with xmllint (libxml2-utils), the
// way a quality system receiving it would check it: offline (--nonet), every key and keyref of
// the schemas enforced; and reading values back. For the tests of the export.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace rivet::qif {

struct Validation {
  bool valid = false;
  std::string output;  // xmllint's messages (the first errors name line and element)
};

// The folder holding QIFApplications/ and QIFLibrary/: $RIVET_QIF_SCHEMA_DIR, else the build's
// default (third_party/qif3 in the source tree).
std::filesystem::path QifSchemaDir();

// Writes `document` to a temporary file and runs
//   xmllint --nonet --noout --schema DIR/QIFApplications/QIFDocument.xsd FILE
// valid is false (with the reason in output) also when xmllint or the schemas are missing.
Validation ValidateQif(const std::string& document);

// Reading a document back, for the tests' comparisons (the writer puts every attribute in
// double quotes, so simple scans suffice): the UserDefinedLinearCharacteristicMeasurement whose
// AttributeStr result_id is `result_id` (empty when none), and the first capture of `pattern`
// (ECMAScript) in `text`, or "(missing)".
// `characteristic` picks one of a rivet's two: "max_abs_height" (the judged one) or "mean_height".
std::string CharacteristicMeasurementOf(const std::string& document, const std::string& result_id,
                                        const std::string& characteristic = "max_abs_height");
std::string FirstMatch(const std::string& text, const std::string& pattern);

// What a consumer's re-check finds: every characteristic measurement's Value judged again by its
// decision rule (AttributeStr decision_rule) against the limits of its definition (through its
// item and nominal), with U = 2 combinedUncertainty, and compared with its status; a measurement
// without a Value must be INDETERMINATE. Then every NumberOutOfTolerance of the Statistics, per
// characteristic, against the FAIL statuses, and the study's fail_rivets and
// inconclusive_rivets against the judged characteristic's FAIL and INDETERMINATE statuses.
// The ValueStats of the mean-height characteristic (the capability's), for FirstMatch.
inline constexpr const char* kMeanHeightStatsPattern =
    "(<ValueStats>\\s*<Attributes n=\"[0-9]+\">\\s*<AttributeStr name=\"characteristic\" "
    "value=\"mean_height\"[\\s\\S]*?</ValueStats>)";

struct Rejudged {
  int measurements = 0, with_value = 0;
  std::map<std::string, std::map<std::string, int>> statuses;  // characteristic -> status -> count
  std::vector<std::string> problems;                           // empty when every status agrees
};
Rejudged RejudgeDocument(const std::string& document);

}  // namespace rivet::qif
