// The QIF export on a constructed part: every document validates against the QIF 3.0 schemas
// (xmllint, every key and keyref), a broken reference does not (so the validation can fail), and
// each rivet's values in the document read back to the statuses it was made from.
#include "clients/qif/qif_export.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <regex>

#include "clients/qif/qif_validation.h"

namespace rivet::qif {
namespace {

using rivet::v1::MeasurementResult;

rivet::v1::RivetStatus Status(const std::string& serial, const std::string& rivet,
                              MeasurementResult::Verdict verdict, double mean_um, double max_abs_um,
                              const std::string& device, int version) {
  rivet::v1::RivetStatus s;
  s.set_aircraft_serial(serial);
  s.set_rivet_id(rivet);
  s.set_result_id("result-" + serial + "-" + rivet);
  s.mutable_measured_at()->set_seconds(1'796'000'000 + static_cast<int>(mean_um * 10));
  s.set_verdict(verdict);
  s.set_reason(verdict == MeasurementResult::PASS ? "" : "a reason & <more>");
  s.set_mean_height_um(mean_um);
  s.set_max_abs_height_um(max_abs_um);
  s.set_mean_uncertainty_um(1.25);
  s.set_max_uncertainty_um(3.0);
  s.set_decision_rule("iso14253");
  s.set_out_of_tolerance_pct(verdict == MeasurementResult::FAIL ? 12.5 : 0.0);
  s.set_tolerance_um(100.0);
  s.set_device_id(device);
  s.set_calibration_version(version);
  s.set_grids(MeasurementResult::BOTH_GRIDS);
  s.set_has_height(true);
  return s;
}

rivet::v1::PartStatistics Part() {
  rivet::v1::PartStatistics p;
  p.set_part_number("D5347001-200");
  p.set_tolerance_um(100.0);
  *p.add_rivets() = Status("MSN0421", "R01", MeasurementResult::PASS, 12.5, 30.0, "RH-0001", 1);
  *p.add_rivets() = Status("MSN0421", "R02", MeasurementResult::FAIL, 104.25, 150.0, "RH-0001", 2);
  rivet::v1::RivetStatus& headless = *p.add_rivets();
  headless = Status("MSN0422", "R01", MeasurementResult::INCONCLUSIVE, 0.0, 0.0, "RH-0002", 1);
  headless.set_has_height(false);
  headless.set_grids(MeasurementResult::NO_GRID);
  rivet::v1::RivetStatus& degraded = *p.add_rivets();
  degraded = Status("MSN0422", "R<&\"'>", MeasurementResult::PASS, -0.1, 8.0, "RH-0002", 1);
  degraded.set_result_id("result-MSN0422-R03");
  degraded.set_grids(MeasurementResult::RED_ONLY);
  degraded.set_degraded(true);
  p.set_rivets_measured(4);
  p.mutable_current()->set_pass(2);
  p.mutable_current()->set_fail(1);
  p.mutable_current()->set_inconclusive(1);
  rivet::v1::HeightSummary& h = *p.mutable_mean_height();
  h.set_count(3);
  h.set_mean_um((12.5 + 104.25 - 0.1) / 3.0);
  h.set_stddev_um(57.3);
  h.set_min_um(-0.1);
  h.set_max_um(104.25);
  rivet::v1::Capability& c = *p.mutable_capability();
  c.set_sample_size(3);
  c.set_confidence_level(0.95);
  c.mutable_pp()->set_value(0.58);
  c.mutable_pp()->set_lower(0.3);
  c.mutable_pp()->set_upper(0.9);
  c.mutable_ppk()->set_value(0.39);
  c.mutable_cp()->set_value(0.75);
  c.mutable_cpk()->set_value(0.51);
  c.set_overall_sigma_um(57.3);
  c.set_within_sigma_um(44.4);
  c.set_within_method(rivet::v1::Capability::MOVING_RANGE);
  c.set_note("normality not tested");
  return p;
}

// Part() and the cases where the two characteristics part ways: a FAIL whose mean height (95 um)
// is inside +-100 (the rivet), an INCONCLUSIVE within U of the limit (decided by the
// value), one INCONCLUSIVE for another reason (its worst point alone would pass), and one judged
// by the simple rule.
rivet::v1::PartStatistics PartWithEdgeCases() {
  rivet::v1::PartStatistics p = Part();
  *p.add_rivets() = Status("MSN0422", "R05", MeasurementResult::FAIL, 95.0, 130.0, "RH-0002", 1);
  *p.add_rivets() = Status("MSN0422", "R06", MeasurementResult::INCONCLUSIVE, 50.0, 99.0, "RH-0002", 1);
  rivet::v1::RivetStatus& unmeasured = *p.add_rivets();
  unmeasured = Status("MSN0422", "R07", MeasurementResult::INCONCLUSIVE, 20.0, 40.0, "RH-0002", 1);
  unmeasured.set_reason(
      "not decidable: every point is inside the tolerance by more than U, but the fitted head "
      "reaches 99.0 um where no point was measured");
  rivet::v1::RivetStatus& simple = *p.add_rivets();
  simple = Status("MSN0422", "R08", MeasurementResult::PASS, 98.0, 100.0, "RH-0002", 1);
  simple.set_decision_rule("simple");
  p.set_rivets_measured(8);
  p.mutable_current()->set_pass(3);
  p.mutable_current()->set_fail(2);
  p.mutable_current()->set_inconclusive(3);
  return p;
}

DocumentInfo Info() {
  DocumentInfo info;
  info.generated_at.set_seconds(1'796'100'000);
  info.application = "rivetctl test";
  info.scope = "part D5347001-200";
  return info;
}

std::vector<Rivet> Rivets(const rivet::v1::PartStatistics& part) {
  std::vector<Rivet> rivets;
  for (const auto& status : part.rivets()) rivets.push_back({part.part_number(), status});
  return rivets;
}

std::string MeasurementOf(const std::string& document, const std::string& result_id) {
  return CharacteristicMeasurementOf(document, result_id);
}

std::string Match(const std::string& text, const std::string& pattern) { return FirstMatch(text, pattern); }

std::string MeanHeightStats(const std::string& document) {
  return FirstMatch(document, kMeanHeightStatsPattern);
}

TEST(QifExport, ResultsDocumentValidatesAndCarriesEachRivet) {
  const rivet::v1::PartStatistics part = Part();
  const std::string document = QifResultsDocument(Info(), Rivets(part));
  const Validation validation = ValidateQif(document);
  ASSERT_TRUE(validation.valid) << validation.output << "\n" << document;

  for (const auto& status : part.rivets()) {
    const std::string block = MeasurementOf(document, status.result_id());
    ASSERT_FALSE(block.empty()) << status.result_id();
    EXPECT_EQ(Match(block, "name=\"max_abs_height_um\" value=\"([^\"]*)\""),
              ExactNumber(status.max_abs_height_um()));
    EXPECT_EQ(Match(block, "name=\"expanded_uncertainty_um\" value=\"([^\"]*)\""), "1.25");
    EXPECT_EQ(Match(block, "name=\"decision_rule\" value=\"([^\"]*)\""), "iso14253");
    EXPECT_EQ(Match(block, "name=\"device_id\" value=\"([^\"]*)\""), status.device_id());
    EXPECT_EQ(Match(block, "name=\"calibration_version\" value=\"([^\"]*)\""),
              std::to_string(status.calibration_version()));
    // The judged characteristic: max |h| with the worst point's U / 2; the mean height its own.
    const std::string mean = CharacteristicMeasurementOf(document, status.result_id(), "mean_height");
    if (status.has_height()) {
      EXPECT_EQ(Match(block, "<Value combinedUncertainty=\"1.5\">([^<]*)</Value>"),
                ExactNumber(status.max_abs_height_um()));
      EXPECT_EQ(Match(mean, "<Value combinedUncertainty=\"0.625\">([^<]*)</Value>"),
                ExactNumber(status.mean_height_um()));
    } else {
      EXPECT_EQ(block.find("<Value"), std::string::npos) << "a rivet without a head has no value";
      EXPECT_EQ(mean.find("<Value"), std::string::npos);
    }
  }
  EXPECT_NE(MeasurementOf(document, "result-MSN0421-R02").find("<CharacteristicStatusEnum>FAIL<"),
            std::string::npos);
  EXPECT_NE(MeasurementOf(document, "result-MSN0422-R01").find(">INDETERMINATE<"), std::string::npos);
  EXPECT_NE(document.find("<Name>R&lt;&amp;&quot;&#39;&gt;</Name>"), std::string::npos) << "escaped rivet id";
  EXPECT_NE(document.find("name=\"degraded\" value=\"true\""), std::string::npos);
  // Two aircraft: two results, two components, one failed and one undecided.
  EXPECT_NE(document.find("<MeasurementResultsSet n=\"2\">"), std::string::npos);
  EXPECT_TRUE(std::regex_search(
      document,
      std::regex("<SerialNumber>MSN0421</SerialNumber>\\s*<Status>\\s*<InspectionStatusEnum>FAIL<")));
  EXPECT_TRUE(std::regex_search(
      document,
      std::regex("<SerialNumber>MSN0422</SerialNumber>\\s*<Status>\\s*<InspectionStatusEnum>UNKNOWN<")));
  // One device record per (head, calibration version): RH-0001 v1, v2, RH-0002 v1.
  EXPECT_NE(document.find("<MeasurementDevices n=\"3\">"), std::string::npos);
}

TEST(QifExport, StatisticsDocumentValidatesWithTheStatisticsValues) {
  const rivet::v1::PartStatistics part = Part();
  const std::string document = QifStatisticsDocument(Info(), part);
  const Validation validation = ValidateQif(document);
  ASSERT_TRUE(validation.valid) << validation.output << "\n" << document;
  const std::string stats = MeanHeightStats(document);
  // The judged characteristic's summary is of the exported max |h|: 30, 150, 8.
  const std::string worst = Match(document,
                                  "(<ValueStats>\\s*<Attributes n=\"[0-9]+\">\\s*<AttributeStr "
                                  "name=\"characteristic\" value=\"max_abs_height\"[\\s\\S]*?</ValueStats>)");
  EXPECT_EQ(Match(worst, "<Maximum>\\s*<Value>([^<]*)<"), "150");
  EXPECT_EQ(Match(worst, "<NumberOutOfTolerance>\\s*<Value>([^<]*)<"), "1");
  EXPECT_EQ(Match(stats, "<Average>\\s*<Value>([^<]*)<"), ExactNumber(part.mean_height().mean_um()));
  EXPECT_EQ(Match(stats, "<StandardDeviation>\\s*<Value>([^<]*)<"), "57.3");
  EXPECT_EQ(Match(stats, "<Minimum>\\s*<Value>([^<]*)<"), "-0.1");
  EXPECT_EQ(Match(stats, "<Maximum>\\s*<Value>([^<]*)<"), "104.25");
  EXPECT_EQ(Match(stats, "<NumberOutOfTolerance>\\s*<Value>([^<]*)<"), "1");  // 104.25 beyond 100
  // Each index under its own element, citing ISO 22514-2; the intervals as attributes.
  const std::string standard = Match(document,
                                     "<Standard id=\"([0-9]+)\">\\s*<Organization>\\s*"
                                     "<StandardsOrganizationEnum>ISO</StandardsOrganizationEnum>\\s*"
                                     "</Organization>\\s*<Designator>22514-2<");
  ASSERT_FALSE(standard.empty());
  EXPECT_EQ(Match(stats, "<Pp>\\s*<StandardId>" + standard + "</StandardId>\\s*<Value>([^<]*)<"), "0.58");
  EXPECT_EQ(Match(stats, "<Ppk>\\s*<StandardId>" + standard + "</StandardId>\\s*<Value>([^<]*)<"), "0.39");
  EXPECT_EQ(Match(stats, "<Cp>\\s*<StandardId>" + standard + "</StandardId>\\s*<Value>([^<]*)<"), "0.75");
  EXPECT_EQ(Match(stats, "<Cpk>\\s*<StandardId>" + standard + "</StandardId>\\s*<Value>([^<]*)<"), "0.51");
  EXPECT_EQ(Match(stats, "name=\"pp_lower\" value=\"([^\"]*)\""), "0.3");
  EXPECT_EQ(Match(stats, "name=\"within_sigma_method\" value=\"([^\"]*)\""), "MOVING_RANGE");
  EXPECT_EQ(Match(stats, "name=\"capability_meaningful\" value=\"([^\"]*)\""), "false");
  EXPECT_EQ(Match(document, "<NumberOfSamples>([^<]*)<"), "4");  // rivets, the headless one included
  // The rivets with a value, by the ids of their characteristic measurements: both stats.
  EXPECT_EQ(Match(document, "<MeasuredIds>\\s*<Ids n=\"([0-9]+)\""), "3");
  EXPECT_EQ(Match(document, "name=\"fail_rivets\" value=\"([^\"]*)\""), "1");
}

// A consumer's re-check: every exported value judged again by its rule against its limits gives
// its status, and the counts are those statuses; both documents stay schema-valid.
TEST(QifExport, EveryStatusAgreesWithItsValueLimitsAndDecisionRule) {
  const rivet::v1::PartStatistics part = PartWithEdgeCases();
  for (const std::string& document :
       {QifResultsDocument(Info(), Rivets(part)), QifStatisticsDocument(Info(), part)}) {
    const Validation validation = ValidateQif(document);
    ASSERT_TRUE(validation.valid) << validation.output;
    const Rejudged rejudged = RejudgeDocument(document);
    EXPECT_TRUE(rejudged.problems.empty()) << ::testing::PrintToString(rejudged.problems);
    EXPECT_EQ(rejudged.measurements, 16);   // two characteristics of 8 rivets
    EXPECT_EQ(rejudged.with_value, 6 + 7);  // no worst value: headless, R07; no mean: headless
    // The judged characteristic's statuses are the verdicts.
    EXPECT_EQ(rejudged.statuses.at("max_abs_height").at("PASS"), part.current().pass());
    EXPECT_EQ(rejudged.statuses.at("max_abs_height").at("FAIL"), part.current().fail());
    EXPECT_EQ(rejudged.statuses.at("max_abs_height").at("INDETERMINATE"), part.current().inconclusive());
  }
  const std::string results = QifResultsDocument(Info(), Rivets(part));
  // The rivet: FAIL on its worst point, its mean height 95 um inside +-100 PASS.
  EXPECT_NE(CharacteristicMeasurementOf(results, "result-MSN0422-R05").find(">FAIL<"), std::string::npos);
  EXPECT_NE(CharacteristicMeasurementOf(results, "result-MSN0422-R05", "mean_height").find(">PASS<"),
            std::string::npos);
  const std::string unmeasured = CharacteristicMeasurementOf(results, "result-MSN0422-R07");
  EXPECT_EQ(unmeasured.find("<Value"), std::string::npos) << "not decided by its value: none given";
  EXPECT_NE(unmeasured.find("name=\"value_decides_verdict\" value=\"false\""), std::string::npos);
  // A status edited against its value is caught: the re-check can fail.
  std::string edited = results;
  const std::string pass = "<CharacteristicStatusEnum>PASS<";
  edited.replace(edited.find(pass), pass.size(), "<CharacteristicStatusEnum>FAIL<");
  EXPECT_FALSE(RejudgeDocument(edited).problems.empty());
}

// The part, the aircraft and the results instances tie the documents together.
TEST(QifExport, PartSerialAndResultsQpidsTieTheDocuments) {
  const rivet::v1::PartStatistics part = Part();
  const std::string results = QifResultsDocument(Info(), Rivets(part));
  DocumentInfo later = Info();
  later.generated_at.set_seconds(later.generated_at.seconds() + 60);
  const std::string statistics = QifStatisticsDocument(later, part);
  EXPECT_EQ(Match(results, "<PartSet n=\"1\">\\s*<Part id=\"[0-9]+\">\\s*<ModelNumber>([^<]*)<"),
            "D5347001-200");
  const std::regex instance("<ThisResultsInstanceQPId>([^<]*)</ThisResultsInstanceQPId>");
  std::vector<std::string> in_results, in_statistics;
  for (auto it = std::sregex_iterator(results.begin(), results.end(), instance); it != std::sregex_iterator();
       ++it)
    in_results.push_back((*it)[1]);
  for (auto it = std::sregex_iterator(statistics.begin(), statistics.end(), instance);
       it != std::sregex_iterator(); ++it)
    in_statistics.push_back((*it)[1]);
  ASSERT_EQ(in_results.size(), 2u);  // one per aircraft
  EXPECT_NE(in_results[0], in_results[1]);
  EXPECT_EQ(in_results, in_statistics) << "same rivets, same results instances, whenever written";
  EXPECT_EQ(Match(statistics, "name=\"results_qpids\" value=\"([^\"]*)\""),
            in_results[0] + " " + in_results[1]);
  EXPECT_NE(Match(results, "<QPId>([^<]*)</QPId>"), Match(statistics, "<QPId>([^<]*)</QPId>"));
  EXPECT_NE(results.find("name=\"aircraft_serial\" value=\"MSN0421\""), std::string::npos);
}

TEST(QifExport, ABrokenReferenceFailsTheValidation) {
  std::string document = QifResultsDocument(Info(), Rivets(Part()));
  const std::string item = "<CharacteristicItemId>";
  const std::size_t at = document.find(item);
  ASSERT_NE(at, std::string::npos);
  document.insert(at + item.size(), "9");  // an id that no item has
  const Validation validation = ValidateQif(document);
  EXPECT_FALSE(validation.valid);
  EXPECT_NE(validation.output.find("keyref"), std::string::npos) << validation.output;
}

TEST(QifExport, NumbersReadBackExactlyInFixedNotation) {
  for (const double value : {0.1, -0.1, 12.5, 1e-5, 123456.789, 2.0 / 3.0, 0.0, -0.0}) {
    const std::string text = ExactNumber(value);
    EXPECT_EQ(text.find('e'), std::string::npos) << text;
    EXPECT_EQ(std::strtod(text.c_str(), nullptr), value) << text;
  }
  EXPECT_EQ(ExactNumber(-0.0), "0");
  EXPECT_THROW(ExactNumber(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

TEST(QifExport, TheDocumentIdIsTheHashOfItsContent) {
  const std::vector<Rivet> rivets = Rivets(Part());
  const std::string a = QifResultsDocument(Info(), rivets);
  DocumentInfo later = Info();
  later.generated_at.set_seconds(later.generated_at.seconds() + 1);
  const std::string b = QifResultsDocument(later, rivets);
  EXPECT_EQ(QifResultsDocument(Info(), rivets), a);
  EXPECT_NE(Match(a, "<QPId>([^<]*)</QPId>"), Match(b, "<QPId>([^<]*)</QPId>"));
  EXPECT_TRUE(
      std::regex_match(Match(a, "<QPId>([^<]*)</QPId>"),
                       std::regex("[0-9a-f]{8}-[0-9a-f]{4}-8[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}")));
}

rivet::v1::GaugeStudy GaugeStudy(bool pooled, rivet::v1::GaugeVerdict verdict) {
  rivet::v1::GaugeStudy s;
  s.set_study_id("GRR-7 <rivets & heads>");
  s.set_parts(10);
  s.set_appraisers(3);
  s.set_trials(3);
  s.set_tolerance_width_um(200.0);
  s.set_interaction_pool_alpha(0.25);
  s.set_study_variation_multiplier(6.0);
  s.set_interaction_pooled(pooled);
  const double sd_um[] = {0.2, 0.25, 0.125, 0.32, 1.1, 1.15};  // EV, AV, interaction, GRR, PV, TV
  rivet::v1::GaugeComponent* components[] = {s.mutable_repeatability(), s.mutable_reproducibility(),
                                             s.mutable_interaction(),   s.mutable_grr(),
                                             s.mutable_part(),          s.mutable_total()};
  for (int i = 0; i < 6; ++i) {
    components[i]->set_sd_um(sd_um[i]);
    components[i]->set_variance_um2(sd_um[i] * sd_um[i]);
    components[i]->set_percent_total_variation(100.0 * sd_um[i] / 1.15);
    components[i]->set_percent_tolerance(100.0 * 6.0 * sd_um[i] / 200.0);
  }
  s.set_distinct_categories(4);
  s.set_verdict(verdict);
  s.set_verdict_tolerance(rivet::v1::ACCEPTABLE);
  s.mutable_intervals()->set_confidence_level(0.95);
  s.mutable_range_method()->mutable_grr()->set_sd_um(0.31);
  return s;
}

// The study as QIF 3.0 GageRandRStudyResults: schema-valid (xmllint, as every document here),
// each component's standard deviation under its own element, the counts and the status.
TEST(QifExport, GaugeStudyDocumentValidatesWithTheComponents) {
  const std::string document = QifGaugeStudyDocument(Info(), GaugeStudy(false, rivet::v1::CONDITIONAL));
  const Validation validation = ValidateQif(document);
  ASSERT_TRUE(validation.valid) << validation.output << "\n" << document;
  EXPECT_EQ(Match(document, "<EquipmentVariation>\\s*<Value>([^<]*)<"), "0.2");
  EXPECT_EQ(Match(document, "<AppraiserVariation>\\s*<Value>([^<]*)<"), "0.25");
  EXPECT_EQ(Match(document, "<Interaction>\\s*<Value>([^<]*)<"), "0.125");
  EXPECT_EQ(Match(document, "<GageRandR>\\s*<Value>([^<]*)<"), "0.32");
  EXPECT_EQ(Match(document, "<PartVariation>\\s*<Value>([^<]*)<"), "1.1");
  EXPECT_EQ(Match(document, "<TotalVariation>\\s*<Value>([^<]*)<"), "1.15");
  EXPECT_EQ(Match(document, "<NumberOfParts>([^<]*)<"), "10");
  EXPECT_EQ(Match(document, "<NumberOfAppraisers>([^<]*)<"), "3");
  EXPECT_EQ(Match(document, "<NumberOfTrials>([^<]*)<"), "3");
  EXPECT_EQ(Match(document, "name=\"range_method_grr_um\" value=\"([^\"]*)\""), "0.31");
  EXPECT_EQ(Match(document, "<StatsEvalStatusEnum>([A-Z]*)<"), "INFORMATIONAL");  // CONDITIONAL
  EXPECT_NE(document.find("GRR-7 &lt;rivets &amp; heads&gt;"), std::string::npos);
  // Pooled, there is no interaction term to export; an unacceptable study is FAIL.
  const std::string pooled = QifGaugeStudyDocument(Info(), GaugeStudy(true, rivet::v1::UNACCEPTABLE));
  ASSERT_TRUE(ValidateQif(pooled).valid) << pooled;
  EXPECT_EQ(pooled.find("<Interaction>"), std::string::npos);
  EXPECT_EQ(Match(pooled, "<StatsEvalStatusEnum>([A-Z]*)<"), "FAIL");
}

}  // namespace
}  // namespace rivet::qif
