#pragma once
// The result of measuring one rivet, and the names of the choices that shape it: the types that
// storage, the API and the clients depend on, with no algorithm (core/pipeline.h measures).
#include <string>
#include <vector>

namespace rivet::core {

enum class Method { kPaper, kDefault };
enum class DecisionRule { kIso14253, kSimple };
enum class Verdict { kPass, kFail, kInconclusive };
// Which grids a result's heights come from: both, fused (the normal case), or one alone because
// the other could not be used (its reason in that ProjectorOutcome's `problem`): a degraded result.
enum class GridUse { kNone, kBoth, kRedOnly, kBlueOnly };

// The model the default method fits over the head disc for its figures (core/height/height.h,
// FitHead); kNone for the paper's mean of the points or when no head was fitted. kQuadratic is
// only read back: records stored before the head model was (storage migration 10) by the default
// method of then, a free quadratic.
enum class HeadModel { kNone, kPlane, kPlaneDome, kQuadratic };

const char* MethodName(Method method);
const char* HeadModelName(HeadModel model);         // "none", "plane", "plane+dome", "quadratic"
HeadModel ParseHeadModel(const std::string& text);  // throws InvalidInputError otherwise
const char* DecisionRuleName(DecisionRule rule);
const char* VerdictName(Verdict verdict);
const char* GridUseName(GridUse grids);  // "none", "both", "red_only", "blue_only"
// Parse "paper" / "default" and "iso14253" / "simple"; throw InvalidInputError otherwise.
Method ParseMethod(const std::string& text);
DecisionRule ParseDecisionRule(const std::string& text);
GridUse ParseGridUse(const std::string& text);
// A degraded result: one grid only (kNone is no measurement at all, not a degraded one).
inline bool IsDegraded(GridUse grids) { return grids == GridUse::kRedOnly || grids == GridUse::kBlueOnly; }

struct MeasuredPoint {
  double u_px = 0.0, v_px = 0.0;  // measured crossing, continuous colour-pixel coordinates
  double theoretical_u_px = 0.0, theoretical_v_px = 0.0;  // its skin-extended node
  double height_um = 0.0;                                 // relative to the skin reference
  bool on_rivet = false;
  bool out_of_tolerance = false;
  bool rejected = false;  // a false measurement, left out of the statistics
  int projector = 0;      // 0 red, 1 blue
};

struct HeadStatistics {
  double mean_height_um = 0.0;
  double max_abs_height_um = 0.0;
  double out_of_tolerance_pct = 0.0;
  int rivet_point_count = 0;
  int skin_point_count = 0;
  double head_tilt_deg = 0.0;
  double head_tilt_direction_deg = 0.0;  // direction of steepest ascent, from +u towards +v
};

struct ProjectorOutcome {
  std::string name;
  bool usable = false;
  std::string problem;  // why not usable
  HeadStatistics statistics;
  double reference_sigma_um = 0.0;  // skin crossings' scatter about the reference
  // Where this frame's pattern lies, fitted on its skin crossings (the per-frame lattice):
  // the lattice origin's offset from the calibration flat's, across the azimuth, reduced to
  // within half a lattice row (px). Along the azimuth a drift cannot be told from the skin's
  // stand-off, so only the across component is a drift indicator of the device.
  bool lattice_fitted = false;
  double pattern_offset_across_px = 0.0;
  int saturated_crossing_count = 0;  // crossings clipped by the sensor: flagged, not measured
  // Crossings off the skin that lay off their node across the azimuth (where a countersink's rim
  // cuts a line): given no height, so not measured (core/grid/grid.h).
  int mislocated_crossing_count = 0;
};

struct StageTimes {
  double channels_ms = 0.0, crossings_ms = 0.0, grid_ms = 0.0, heights_ms = 0.0, total_ms = 0.0;
};

struct MeasurementResult {
  Verdict verdict = Verdict::kInconclusive;
  std::string reason;
  GridUse grids = GridUse::kNone;  // kRedOnly / kBlueOnly: degraded, one grid only
  Method method = Method::kDefault;
  DecisionRule decision_rule = DecisionRule::kIso14253;
  double tolerance_um = 100.0;
  HeadStatistics statistics;         // fused over both grids
  double mean_uncertainty_um = 0.0;  // expanded, k = 2
  double max_uncertainty_um = 0.0;   // expanded, k = 2, of the worst point
  bool head_found = false;
  double head_centre_u_px = 0.0, head_centre_v_px = 0.0, head_diameter_px = 0.0;
  // The head's circle was found on its rim in the image (core/grid/head_rim.h); false: drawn
  // through the outermost head crossings only (no ring seen), so that the head's figures depend
  // more on where the points fall, and a hidden part of the head moves them more.
  bool head_circle_from_rim = false;
  // How the head's figures were drawn: the model fitted over the head disc, and the fraction of
  // the disc's equal-area cells holding a point (1: covered all over; a shadow or a hidden sector
  // lowers it, and the stated uncertainty grows with the gap instead of the mean moving).
  HeadModel head_model = HeadModel::kNone;
  double head_coverage = 0.0;
  // The fitted head's largest |height| over its disc (um; 0 without a head fit). A PASS needs it
  // inside the tolerance by U as well as every point: a shadow or a hidden stretch that takes the
  // head's highest part must not pass the rivet on the points that remain.
  double head_model_max_abs_um = 0.0;
  ProjectorOutcome red, blue;
  double red_blue_difference_um = 0.0;  // red head mean minus blue's
  std::vector<MeasuredPoint> points;
  StageTimes times;
};

}  // namespace rivet::core
