#include "clients/cli/study_command.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "api/conversion.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/export_command.h"
#include "clients/cli/server_commands.h"
#include "clients/cli/table.h"

namespace rivet::client {
namespace {

namespace v1 = rivet::v1;

std::string Optional(bool has, double value, int decimals) { return has ? Fixed(value, decimals) : "-"; }

// Sums of squares and variance components span many decades (an AV of 0.006 um^2 beside a PV of
// thousands): four significant digits, so that a small component never prints as 0.0000.
std::string Significant(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.4g", value);
  return text;
}

std::string AnovaText(const v1::AnovaTable& table) {
  Table text({"source", "df", "SS_um2", "MS_um2", "F", "p"});
  const auto add = [&](const char* name, const v1::AnovaRow& row) {
    text.Add({name, std::to_string(row.df()), Significant(row.ss_um2()), Significant(row.ms_um2()),
              Optional(row.has_f(), row.f(), 3), Optional(row.has_p(), row.p(), 4)});
  };
  add("part", table.part());
  add("appraiser", table.appraiser());
  if (table.interaction_included()) add("part x appraiser", table.interaction());
  add(table.interaction_included() ? "repeatability" : "repeatability (pooled)", table.repeatability());
  add("total", table.total());
  return text.Text();
}

std::string VerdictText(v1::GaugeVerdict verdict) { return v1::GaugeVerdict_Name(verdict); }

void AddComponent(Table& text, const char* name, const v1::GaugeComponent& c) {
  text.Add({name, Significant(c.variance_um2()), Significant(c.sd_um()), Significant(c.study_variation_um()),
            Fixed(c.percent_total_variation(), 2), Fixed(c.percent_contribution(), 2),
            Optional(c.has_percent_tolerance(), c.percent_tolerance(), 2)});
}

Table ComponentTable() {
  return Table(
      {"component", "variance_um2", "sd_um", "study_var_um", "%study_var", "%contribution", "%tolerance"});
}

std::string ComponentsText(const v1::GaugeStudy& s) {
  Table text = ComponentTable();
  const auto add = [&](const char* name, const v1::GaugeComponent& c) { AddComponent(text, name, c); };
  add("repeatability (EV)", s.repeatability());
  add(s.interaction_pooled() ? "reproducibility (AV, appraiser)"
                             : "reproducibility (AV, appraiser + interaction)",
      s.reproducibility());
  add("  appraiser", s.appraiser());
  add("  part x appraiser", s.interaction());
  add("gauge R&R (GRR)", s.grr());
  add("part (PV)", s.part());
  add("total (TV)", s.total());
  return text.Text();
}

std::string ExcludedText(const google::protobuf::RepeatedPtrField<v1::ExcludedResult>& excluded) {
  if (excluded.empty()) return "results left out: none\n";
  Table text({"result_id", "reason", "serial", "rivet"});
  for (const v1::ExcludedResult& e : excluded) {
    std::string reason = v1::ExclusionReason_Name(e.reason());
    text.Add({e.result_id(), reason, e.aircraft_serial(), e.rivet_id()});
  }
  return "results left out: " + std::to_string(excluded.size()) + "\n" + text.Text();
}

template <typename Readings>
std::string ReadingsText(const Readings& readings) {
  Table text({"part", "appraiser", "trial", "mean_um", "device", "calibration", "result_id"});
  for (const v1::StudyReading& r : readings) {
    text.Add({r.part(), r.appraiser(), std::to_string(r.trial()), Fixed(r.mean_height_um(), 3), r.device_id(),
              std::to_string(r.calibration_version()), r.result_id()});
  }
  return text.Text();
}

std::string Join(const google::protobuf::RepeatedPtrField<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

std::string Line(const char* format, auto... values) {
  char line[512];
  std::snprintf(line, sizeof(line), format, values...);
  return line;
}

// The MLS confidence intervals, the variances also as standard deviations.
std::string IntervalsText(const v1::GaugeIntervals& i) {
  Table table({"quantity", "estimate", "lower", "upper"});
  const auto variance = [&](const char* name, const v1::EstimateInterval& v) {
    table.Add({name, Significant(std::sqrt(v.estimate())), Significant(std::sqrt(v.lower())),
               Significant(std::sqrt(v.upper()))});
  };
  variance("EV sd_um", i.repeatability_variance_um2());
  variance("PV sd_um", i.part_variance_um2());
  variance("GRR sd_um", i.grr_variance_um2());
  variance("TV sd_um", i.total_variance_um2());
  table.Add({"%GRR", Fixed(i.percent_grr().estimate(), 2), Fixed(i.percent_grr().lower(), 2),
             Fixed(i.percent_grr().upper(), 2)});
  table.Add({"1.41 PV/GRR (ndc before truncation)", Fixed(i.ndc_ratio().estimate(), 2),
             Fixed(i.ndc_ratio().lower(), 2), Fixed(i.ndc_ratio().upper(), 2)});
  return Line("\n%.0f %% confidence intervals (MLS, Burdick, Borror & Montgomery 2005)\n",
              100.0 * i.confidence_level()) +
         table.Text();
}

// The AIAG average-and-range method's data sheet and report, as the manual's GRR form lays it out.
std::string RangeMethodText(const v1::GaugeStudy& s) {
  const v1::GaugeRangeMethod& r = s.range_method();
  std::string text = Line(
      "\nAIAG average-and-range method (no interaction term; K1 %.4f, K2 %.4f, K3 %.4f)\n"
      "Rbar %s um  Xdiff %s um  Rp %s um  range UCL (D4 Rbar) %s um: %d cell range(s) above it%s\n",
      r.k1(), r.k2(), r.k3(), Significant(r.average_range_um()).c_str(),
      Significant(r.appraiser_average_difference_um()).c_str(),
      Significant(r.part_average_range_um()).c_str(), Significant(r.range_upper_limit_um()).c_str(),
      r.ranges_above_limit(),
      r.ranges_above_limit() > 0 ? " (AIAG: re-measure those cells before the study counts)" : "");
  Table table = ComponentTable();
  AddComponent(table, "repeatability (EV)", r.repeatability());
  AddComponent(table, "reproducibility (AV)", r.reproducibility());
  AddComponent(table, "gauge R&R (GRR)", r.grr());
  AddComponent(table, "part (PV)", r.part());
  AddComponent(table, "total (TV)", r.total());
  text += table.Text();
  text += Line("%%GRR %.2f %% of the total variation: %s", r.grr().percent_total_variation(),
               v1::GaugeVerdict_Name(r.verdict()).c_str());
  if (r.grr().has_percent_tolerance())
    text += Line("; %.2f %% of the tolerance: %s", r.grr().percent_tolerance(),
                 v1::GaugeVerdict_Name(r.verdict_tolerance()).c_str());
  text += Line("; ndc %d%s%s\n", r.distinct_categories(), r.distinct_categories_note().empty() ? "" : "; ",
               r.distinct_categories_note().c_str());
  return text;
}

struct StudyFlags {
  std::string study_id, qif;
  std::optional<double> tolerance_width_um, pool_alpha, study_variation, reference_um, k_percent,
      l_multiplier, resolution_um, confidence;
  bool type1 = false, readings = false, json = false;
};

int RunGaugeStudy(RivetClient& client, const StudyFlags& flags) {
  v1::GetGaugeStudyRequest request;
  request.set_study_id(flags.study_id);
  if (flags.tolerance_width_um) request.set_tolerance_width_um(*flags.tolerance_width_um);
  if (flags.pool_alpha) request.set_interaction_pool_alpha(*flags.pool_alpha);
  if (flags.confidence) request.set_confidence_level(*flags.confidence);
  if (flags.study_variation) request.set_study_variation_multiplier(*flags.study_variation);
  v1::GaugeStudy study;
  const grpc::Status status = client.statistics().GetGaugeStudy(client.NewContext().get(), request, &study);
  if (!status.ok()) return ReportStatus(status, "study");
  std::printf("%s", flags.json ? (api::ToJson(study, true) + "\n").c_str()
                               : GaugeStudyText(study, flags.readings).c_str());
  if (!flags.qif.empty()) {
    qif::DocumentInfo document;
    if (const grpc::Status info = QifDocumentInfo(client, "gauge R&R study " + flags.study_id, &document);
        !info.ok())
      return ReportStatus(info, "study --qif");
    WriteExport(flags.qif, qif::QifGaugeStudyDocument(document, study));
    std::fprintf(stderr, "%s: QIF 3.0 GageRandRStudyResults of study %s\n", flags.qif.c_str(),
                 flags.study_id.c_str());
  }
  return kExitOk;
}

int RunType1Study(RivetClient& client, const StudyFlags& flags) {
  if (!flags.reference_um)
    throw std::invalid_argument("--type1 needs --reference-um, the reference's height");
  v1::GetType1StudyRequest request;
  request.set_study_id(flags.study_id);
  request.set_reference_um(*flags.reference_um);
  if (flags.tolerance_width_um) request.set_tolerance_width_um(*flags.tolerance_width_um);
  if (flags.k_percent) request.set_percent_of_tolerance(*flags.k_percent);  // the server checks both
  if (flags.l_multiplier) request.set_sigma_multiplier(*flags.l_multiplier);
  if (flags.resolution_um) request.set_resolution_um(*flags.resolution_um);
  v1::Type1Study study;
  const grpc::Status status = client.statistics().GetType1Study(client.NewContext().get(), request, &study);
  if (!status.ok()) return ReportStatus(status, "study --type1");
  std::printf("%s", flags.json ? (api::ToJson(study, true) + "\n").c_str() : Type1StudyText(study).c_str());
  return kExitOk;
}

}  // namespace

std::string GaugeStudyText(const v1::GaugeStudy& s, bool with_readings) {
  std::string text =
      Line("gauge R&R study %s: %d parts x %d appraisers x %d trials, tolerance width %.1f um\n",
           s.study_id().c_str(), s.parts(), s.appraisers(), s.trials(), s.tolerance_width_um());
  text += "appraisers: " + Join(s.appraiser_names()) + "\nparts: " + Join(s.part_names()) + "\n";
  text += Line("grand mean %.3f um\n\nANOVA with interaction\n", s.grand_mean_um());
  text += AnovaText(s.with_interaction());
  const v1::AnovaRow& interaction = s.with_interaction().interaction();
  if (s.interaction_pooled()) {
    // AIAG pools at 0.25; Minitab 19 and later at 0.05 (--pool-alpha): say which was used.
    text += Line(
        "interaction p = %.4f > %.2f: pooled into the repeatability (AIAG's level 0.25; Minitab "
        "uses 0.05, --pool-alpha)\n\nANOVA without interaction\n",
        interaction.p(), s.interaction_pool_alpha());
    text += AnovaText(s.without_interaction());
  } else {
    text += Line("interaction p = %.4f <= %.2f: kept\n", interaction.p(), s.interaction_pool_alpha());
  }
  text += Line("\nvariance components (study variation = %.2f sd)\n", s.study_variation_multiplier());
  text += ComponentsText(s);
  text += Line(
      s.interaction_pooled()
          ? "\n%%EV %.2f %%  %%AV %.2f %% (appraiser; interaction pooled)  %%GRR %.2f %%  %%PV %.2f %% of "
            "the total variation\n"
          : "\n%%EV %.2f %%  %%AV %.2f %% (appraiser + part x appraiser)  %%GRR %.2f %%  %%PV %.2f %% "
            "of the total variation\n",
      s.repeatability().percent_total_variation(), s.reproducibility().percent_total_variation(),
      s.grr().percent_total_variation(), s.part().percent_total_variation());
  text += Line("%%GRR %.2f %% of the total variation: %s\n", s.grr().percent_total_variation(),
               VerdictText(s.verdict()).c_str());
  if (s.grr().has_percent_tolerance()) {
    text += Line("%%GRR %.2f %% of the tolerance (%.1f um): %s\n", s.grr().percent_tolerance(),
                 s.tolerance_width_um(), VerdictText(s.verdict_tolerance()).c_str());
  }
  text += Line("number of distinct categories ndc %d%s%s%s\n", s.distinct_categories(),
               s.distinct_categories() >= 5 ? "" : " (AIAG asks for at least 5)",
               s.distinct_categories_note().empty() ? "" : "; ", s.distinct_categories_note().c_str());
  if (s.has_intervals()) text += IntervalsText(s.intervals());
  if (s.has_range_method()) text += RangeMethodText(s);
  if (with_readings) text += "\nreadings\n" + ReadingsText(s.readings());
  return text + "\n" + ExcludedText(s.excluded());
}

std::string Type1StudyText(const v1::Type1Study& s) {
  std::string text = Line("type 1 study %s: part %s, appraiser %s, %d readings\n", s.study_id().c_str(),
                          s.part().c_str(), s.appraiser().c_str(), s.count());
  text += Line("reference %.3f um, tolerance width %.1f um (K %.0f %%, L %.1f)\n", s.reference_um(),
               s.tolerance_width_um(), s.percent_of_tolerance(), s.sigma_multiplier());
  text += Line("mean %.3f um  s %.4f um  bias %+.3f um  t %.3f  p %.4f%s\n", s.mean_um(), s.stddev_um(),
               s.bias_um(), s.bias_t(), s.bias_p(), s.bias_significant() ? " (significant)" : "");
  text += Line("Cg %.2f  Cgk %.2f  %%Var(repeatability) %.2f %%  %%Var(repeatability and bias) %.2f %%\n",
               s.cg(), s.cgk(), s.percent_var_repeatability(), s.percent_var_repeatability_and_bias());
  text += std::string(s.capable() ? "capable (Cg and Cgk >= 1.33)\n" : "NOT capable (Cg or Cgk < 1.33)\n");
  if (s.has_percent_resolution()) {
    text += Line("resolution %s um = %.2f %% of the tolerance: %s (VDA 5: at most %.1f %%)\n",
                 Significant(s.resolution_um()).c_str(), s.percent_resolution(),
                 s.resolution_adequate() ? "adequate" : "NOT adequate", s.max_resolution_percent());
  } else {
    text += "resolution not given (--resolution-um): not checked against 5 % of the tolerance\n";
  }
  return text + "\nreadings\n" + ReadingsText(s.readings()) + "\n" + ExcludedText(s.excluded());
}

void AddStudyCommand(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  auto flags = std::make_shared<StudyFlags>();
  CLI::App* command = app.add_subcommand(
      "study",
      "gauge R&R (ANOVA and AIAG average-and-range) or type 1 study of the results measured with --study ID");
  command->add_option("study_id", flags->study_id, "the study id the measurements were tagged with")
      ->required();
  command->add_option("--tolerance-width-um", flags->tolerance_width_um,
                      "USL - LSL in um (default: twice the measurements' tolerance)");
  command->add_option("--confidence", flags->confidence,
                      "two-sided level of the MLS confidence intervals, in (0, 1) (default 0.95)");
  command->add_option("--pool-alpha", flags->pool_alpha,
                      "pool the interaction when its p-value is above this (default 0.25)");
  command->add_option("--study-variation", flags->study_variation, "sd multiplier (default 6)");
  command->add_flag("--type1", flags->type1, "a type 1 study (Cg, Cgk) of one reference rivet");
  command->add_option("--reference-um", flags->reference_um, "type 1: the reference rivet's height, um");
  command->add_option("--k-percent", flags->k_percent,
                      "type 1: K, % of the tolerance the spread is judged against (default 20)");
  command->add_option("--l-multiplier", flags->l_multiplier,
                      "type 1: L, the spread as this many standard deviations (default 6)");
  command->add_option("--resolution-um", flags->resolution_um,
                      "type 1: the gauge's resolution in um, checked against 5 % of the tolerance (VDA 5)");
  command->add_option(
      "--qif", flags->qif,
      "also write the gauge R&R study as a QIF 3.0 GageRandRStudyResults document to this file");
  command->add_flag("--readings", flags->readings, "also list the readings");
  command->add_flag("--json", flags->json, "print rivet.v1.GaugeStudy (or Type1Study) as JSON");
  command->callback([flags, &connection, &exit_code] {
    RivetClient client(connection);
    exit_code = flags->type1 ? RunType1Study(client, *flags) : RunGaugeStudy(client, *flags);
  });
}

}  // namespace rivet::client
