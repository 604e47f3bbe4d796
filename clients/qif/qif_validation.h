#pragma once
// Validation of a QIF document against the QIF 3.0 schemas with xmllint (libxml2-utils), the
// way a quality system receiving it would check it: offline (--nonet), every key and keyref of
// the schemas enforced; and reading values back. For the tests of the export.
#include <filesystem>
#include <string>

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
std::string CharacteristicMeasurementOf(const std::string& document, const std::string& result_id);
std::string FirstMatch(const std::string& text, const std::string& pattern);

}  // namespace rivet::qif
