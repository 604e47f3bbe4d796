// Physics tests of the simulator: measured on rendered frames with estimators written here,
// independent of the measurement core, against DEVICE.md's numbers.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/image/frame.h"
#include "core/sim/brushing.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"
#include "core/sim/surface.h"
#include "core/sim/truth.h"
#include "core/util/error.h"

namespace rivet::sim {
namespace {

// Channel c (0 R, 1 G, 2 B) of a BGR colour frame as floats.
cv::Mat1f Channel(const cv::Mat& bgr, int c) {
  cv::Mat planes[3];
  cv::split(bgr, planes);
  cv::Mat1f out;
  planes[2 - c].convertTo(out, CV_32F);
  return out;
}

// Mean over rows (axis 0 -> profile along u) or columns (axis 1 -> profile along v) of a window.
std::vector<double> Profile(const cv::Mat1f& image, cv::Rect window, int axis) {
  cv::Mat1f reduced;
  cv::reduce(image(window), reduced, axis, cv::REDUCE_AVG, CV_32F);
  return std::vector<double>(reduced.begin(), reduced.end());
}

std::complex<double> Dft(const std::vector<double>& x, double frequency) {
  std::complex<double> sum = 0.0;
  const double n = static_cast<double>(x.size());
  double mean = 0.0;
  for (const double value : x) mean += value / n;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double hann = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * (k + 0.5) / n);
    sum +=
        hann * (x[k] - mean) * std::polar(1.0, -2.0 * std::numbers::pi * frequency * static_cast<double>(k));
  }
  return sum;
}

// Period of the strongest component within +-8 % of `expected`, by a fine frequency scan.
double MeasurePeriod(const std::vector<double>& x, double expected) {
  double best_f = 0.0, best = -1.0;
  for (double f = 0.92 / expected; f <= 1.08 / expected; f += 1e-7) {
    const double magnitude = std::abs(Dft(x, f));
    if (magnitude > best) {
      best = magnitude;
      best_f = f;
    }
  }
  return 1.0 / best_f;
}

// Shift (in samples) of `moved` relative to `reference` at a known frequency, from DFT phases.
double MeasureShift(const std::vector<double>& reference, const std::vector<double>& moved, double period) {
  const double f = 1.0 / period;
  const double phase = std::arg(Dft(moved, f) / Dft(reference, f));
  return -phase / (2.0 * std::numbers::pi * f);
}

Scene FlatPlate() {
  Scene scene = PresetScene("flat_plate");
  return scene;
}

// The lens's radial distortion (DeviceTruth::distortion_corner_pct): the frame's corner point is
// imaged that percentage of its radius further out, the centre stays, and the inverse map used
// by the renderer and the truth undoes the forward one.
TEST(Simulator, LensDistortionMovesTheCornerByItsPercentageAndInverts) {
  Scene scene = PresetScene("nominal");
  scene.device.distortion_corner_pct = 0.1;
  const SurfaceModel surface(scene);
  const double p = scene.device.pixel_pitch_um;
  const double cx = 0.5 * scene.device.width_px * p, cy = 0.5 * scene.device.height_px * p;
  double x = 0.0, y = 0.0;  // the frame's corner, object side
  surface.ImageOfObject(x, y);
  EXPECT_NEAR(std::hypot(x - cx, y - cy) / std::hypot(cx, cy), 1.001, 1e-9);
  double centre_x = cx, centre_y = cy;
  surface.ImageOfObject(centre_x, centre_y);
  EXPECT_DOUBLE_EQ(centre_x, cx);
  EXPECT_DOUBLE_EQ(centre_y, cy);
  for (const auto& [u_px, v_px] :
       {std::pair{3.0, 5.0}, std::pair{1500.0, 200.0}, std::pair{2040.0, 1490.0}}) {
    double ox = u_px * p, oy = v_px * p;
    surface.ObjectOfImage(ox, oy);
    EXPECT_GT(std::hypot(u_px * p - ox, v_px * p - oy), 0.0);  // moved towards the centre
    surface.ImageOfObject(ox, oy);
    EXPECT_NEAR(ox, u_px * p, 1e-4) << u_px;
    EXPECT_NEAR(oy, v_px * p, 1e-4) << v_px;
  }
  scene.device.distortion_corner_pct = 1.5;
  EXPECT_NE(scene.device.Check().find("distortion_corner_pct"), std::string::npos);
}

// What a real lens adds to the one-term model: its axis off the frame centre (the axis stays
// put, not the frame centre) and a fifth-order term (its share adds at the corner).
TEST(Simulator, LensDistortionAxisAndFifthOrderTermAreTheLenss) {
  Scene scene = PresetScene("nominal");
  scene.device.distortion_corner_pct = 0.1;
  scene.device.distortion_k2_corner_pct = 0.03;
  scene.device.distortion_centre_u_px = 60.0;
  scene.device.distortion_centre_v_px = -40.0;
  ASSERT_EQ(scene.device.Check(), "");
  const SurfaceModel surface(scene);
  const double p = scene.device.pixel_pitch_um;
  const double ax = (0.5 * scene.device.width_px + 60.0) * p, ay = (0.5 * scene.device.height_px - 40.0) * p;
  double x = ax, y = ay;
  surface.ImageOfObject(x, y);
  EXPECT_DOUBLE_EQ(x, ax);
  EXPECT_DOUBLE_EQ(y, ay);
  const double corner = std::hypot(0.5 * scene.device.width_px * p, 0.5 * scene.device.height_px * p);
  x = ax + corner;  // a corner's distance from the axis, along u
  y = ay;
  surface.ImageOfObject(x, y);
  EXPECT_NEAR((x - ax) / corner, 1.0013, 1e-9);
  surface.ObjectOfImage(x, y);
  EXPECT_NEAR(x, ax + corner, 1e-4);
  scene.device.distortion_centre_u_px = 250.0;
  EXPECT_NE(scene.device.Check().find("distortion_centre_u_px"), std::string::npos);
}

TEST(Simulator, LatticePeriodsOnFlatFrameMatchDeviceMd) {
  const Scene scene = FlatPlate();
  const RenderedFrame frame = Render(scene);
  ASSERT_EQ(frame.colour.cols, 2048);
  ASSERT_EQ(frame.colour.rows, 1500);
  ASSERT_EQ(frame.colour.type(), CV_8UC3);
  const cv::Mat1f red = Channel(frame.colour, 0), blue = Channel(frame.colour, 2);
  // Inside each grid's extent (red ~[304, 1744] x [241, 1259] px, blue larger).
  const cv::Rect window(420, 320, 1200, 860);
  EXPECT_NEAR(MeasurePeriod(Profile(red, window, 0), 27.17), 27.172, 0.02);  // along phi = 0
  EXPECT_NEAR(MeasurePeriod(Profile(red, window, 1), 19.21), 19.214, 0.02);  // across
  EXPECT_NEAR(MeasurePeriod(Profile(blue, window, 0), 54.35), 54.345, 0.05);
  EXPECT_NEAR(MeasurePeriod(Profile(blue, window, 1), 38.43), 38.428, 0.05);
}

TEST(Simulator, ProudStepShiftsRedTowardsRedProjectorAndBlueAway) {
  Scene flat = FlatPlate();
  Scene step = flat;
  step.rivet.present = true;
  step.rivet.diameter_mm = 9.0;
  step.rivet.height_um = 100.0;
  step.rivet.ring_width_um = 0.0;
  step.rivet.impact_mark_diameter_mm = 0.0;
  step.appearance.head_finish = Finish::kPaint;
  // Without crosstalk: blue's second harmonic falls exactly on red's fundamental (378.79 um =
  // 2 x 189.39 um), and its leak into the red channel would bias this phase estimate by ~0.1 px.
  for (Scene* scene : {&flat, &step}) {
    const double red[3] = {1.0, 0.0, 0.0}, blue[3] = {0.0, 0.0, 1.0};
    std::copy(red, red + 3, scene->device.red_led_rgb);
    std::copy(blue, blue + 3, scene->device.blue_led_rgb);
  }
  const RenderedFrame flat_frame = Render(flat), step_frame = Render(step);
  const cv::Rect window(1024 - 250, 750 - 250, 500, 500);  // inside the head, clear of its rim
  const double red_shift = MeasureShift(Profile(Channel(flat_frame.colour, 0), window, 0),
                                        Profile(Channel(step_frame.colour, 0), window, 0), 27.172);
  const double blue_shift = MeasureShift(Profile(Channel(flat_frame.colour, 2), window, 0),
                                         Profile(Channel(step_frame.colour, 2), window, 0), 54.345);
  // 100 um x tan(45 deg) / 9.857 um = 10.145 px, along +u for red (phi 0), -u for blue (phi 180).
  EXPECT_NEAR(red_shift, 10.145, 0.05);
  EXPECT_NEAR(blue_shift, -10.145, 0.05);
}

// The shadow of a head on the irradiance of one projector, along rows through the head centre.
struct ShadowCheck {
  int dark_rows = 0, lit_before_rows = 0, rows = 0;
};

ShadowCheck CheckShadow(const cv::Mat1f& irradiance, double centre_x_raw, double centre_y_raw,
                        double radius_raw, double length_raw, double direction, bool inside) {
  ShadowCheck check;
  for (int i = static_cast<int>(centre_y_raw) - 20; i <= static_cast<int>(centre_y_raw) + 20; ++i) {
    const double dy = i + 0.5 - centre_y_raw;
    const double half_chord = std::sqrt(radius_raw * radius_raw - dy * dy);
    // Rim on the side away from the projector (direction -1: the -u side) for a proud head, the
    // near side for a sunk head; the shadow runs from the rim `length_raw` away from the projector.
    const double rim = inside ? centre_x_raw - direction * half_chord : centre_x_raw + direction * half_chord;
    const double far = rim + direction * length_raw;
    const double lo = std::min(rim, far), hi = std::max(rim, far);
    bool dark = true;
    for (int j = static_cast<int>(lo) + 2; j <= static_cast<int>(hi) - 2; ++j)
      dark &= irradiance(i, j) == 0.0f;
    float beyond = 0.0f;  // just past the shadow's far end the pattern is back
    for (int k = 2; k < 60; ++k)
      beyond = std::max(beyond, irradiance(i, static_cast<int>(far + direction * k)));
    check.dark_rows += dark ? 1 : 0;
    check.lit_before_rows += beyond > 0.5f ? 1 : 0;
    ++check.rows;
  }
  return check;
}

TEST(Simulator, CastShadowsFallAwayFromEachProjectorWithLengthHTanTheta) {
  for (const double height_um : {200.0, -200.0}) {
    Scene scene = FlatPlate();
    scene.rivet.present = true;
    scene.rivet.height_um = height_um;
    scene.rivet.ring_width_um = 0.0;
    RenderOptions options;
    options.keep_raw = true;
    const RenderedFrame frame = Render(scene, options);
    const double raw_pitch = 0.5 * scene.device.pixel_pitch_um;
    const double cx = 1024.0 * 2, cy = 750.0 * 2, radius = 3000.0 / raw_pitch;
    const double length = std::abs(height_um) / raw_pitch;  // tan(45 deg) = 1
    const bool sunk = height_um < 0;
    // Proud: red (at +u) shadows the skin beyond the -u rim; blue (at -u) beyond the +u rim.
    // Sunk: the skin edge shadows the head inside the rim nearest each projector.
    const ShadowCheck red =
        CheckShadow(frame.irradiance_red, cx, cy, radius, length, sunk ? -1.0 : -1.0, sunk);
    const ShadowCheck blue =
        CheckShadow(frame.irradiance_blue, cx, cy, radius, length, sunk ? 1.0 : 1.0, sunk);
    EXPECT_EQ(red.dark_rows, red.rows) << "height " << height_um;
    EXPECT_EQ(blue.dark_rows, blue.rows) << "height " << height_um;
    EXPECT_GT(red.lit_before_rows, red.rows / 2) << "height " << height_um;
    EXPECT_GT(blue.lit_before_rows, blue.rows / 2) << "height " << height_um;
    // And no shadow on the side facing the projector: red's +u rim of a proud head is lit.
    if (!sunk) {
      const ShadowCheck wrong_side = CheckShadow(frame.irradiance_red, cx, cy, radius, length, 1.0, false);
      EXPECT_EQ(wrong_side.dark_rows, 0);
    }
  }
}

TEST(Simulator, PngIsRgbInAStandardReaderAndRawBinsToTheColourFrame) {
  Scene scene = PresetScene("nominal");
  scene.sensor.colour_bits = 16;
  RenderOptions options;
  options.keep_raw = true;
  const RenderedFrame frame = Render(scene, options);
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", frame.colour, png));
  // IHDR: bit depth at byte 24, colour type at byte 25 (2 = truecolour RGB).
  EXPECT_EQ(png[24], 16);
  EXPECT_EQ(png[25], 2);
  const cv::Mat read_back = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(read_back.type(), CV_16UC3);
  EXPECT_EQ(cv::norm(read_back, frame.colour, cv::NORM_INF), 0.0);

  std::vector<std::uint8_t> raw_png;
  ASSERT_TRUE(cv::imencode(".png", frame.raw, raw_png));
  EXPECT_EQ(raw_png[25], 0);  // greyscale
  const core::ColourFrame from_raw = core::DecodeFrame(raw_png);
  const core::ColourFrame from_colour = core::DecodeFrame(png);
  EXPECT_LT(cv::norm(from_raw.red, from_colour.red, cv::NORM_INF), 1e-4);
  EXPECT_LT(cv::norm(from_raw.green, from_colour.green, cv::NORM_INF), 1e-4);
  EXPECT_LT(cv::norm(from_raw.blue, from_colour.blue, cv::NORM_INF), 1e-4);
}

TEST(Simulator, DeterministicForASeed) {
  Scene scene = PresetScene("raw_glitter");
  const cv::Mat first = Render(scene).colour;
  const cv::Mat second = Render(scene).colour;
  EXPECT_EQ(cv::norm(first, second, cv::NORM_INF), 0.0);
  scene.seed += 1;
  EXPECT_GT(cv::norm(first, Render(scene).colour, cv::NORM_L1), 0.0);
}

TEST(Simulator, NuisancesShowInTheFrame) {
  Scene clean = PresetScene("flush");
  clean.sensor.full_well_e = 0.0;
  clean.sensor.read_noise_dn = 0.0;
  Scene dusty = clean;
  dusty.appearance.dust_count = 30;
  dusty.appearance.dust_attenuation = 0.6;
  const cv::Mat a = Render(clean).colour, b = Render(dusty).colour;
  // Dust only darkens, and visibly so in small blobs.
  cv::Mat brighter, much_darker;
  cv::compare(b, a + cv::Scalar::all(1), brighter, cv::CMP_GT);
  EXPECT_EQ(cv::countNonZero(brighter.reshape(1)), 0);
  cv::Mat1f red_a = Channel(a, 0), red_b = Channel(b, 0);
  cv::compare(red_b, 0.8 * red_a - 1.0, much_darker, cv::CMP_LT);
  EXPECT_GT(cv::countNonZero(much_darker), 500);
  EXPECT_LT(cv::countNonZero(much_darker), 60000);
  // Crosstalk: the green channel sees both grids.
  const cv::Mat1f green = Channel(a, 1);
  const cv::Rect window(420, 320, 1200, 860);
  const std::vector<double> profile = Profile(green, window, 0);
  EXPECT_GT(std::abs(Dft(profile, 1.0 / 27.172)), 10.0 * std::abs(Dft(profile, 1.0 / 23.0)));
}

// Correlation of `field` with itself shifted by `lag_um` along the unit direction (dx, dy).
double Autocorrelation(const cv::Mat1f& field, double pitch_um, double dx, double dy, double lag_um) {
  const int su = static_cast<int>(std::lround(lag_um * dx / pitch_um));
  const int sv = static_cast<int>(std::lround(lag_um * dy / pitch_um));
  double sum_ab = 0.0, sum_a = 0.0, sum_b = 0.0, sum_aa = 0.0, sum_bb = 0.0, n = 0.0;
  for (int v = std::max(0, -sv); v < std::min(field.rows, field.rows - sv); v += 2) {
    for (int u = std::max(0, -su); u < std::min(field.cols, field.cols - su); u += 2) {
      const double a = field(v, u), b = field(v + sv, u + su);
      sum_ab += a * b;
      sum_a += a;
      sum_b += b;
      sum_aa += a * a;
      sum_bb += b * b;
      n += 1.0;
    }
  }
  const double cov = sum_ab / n - sum_a / n * sum_b / n;
  return cov / std::sqrt((sum_aa / n - sum_a / n * sum_a / n) * (sum_bb / n - sum_b / n * sum_b / n));
}

// The streak model: long along the brushing direction, a streak's width across it, finite
// length (the old value noise is correlated without end along it), zero mean, unit variance,
// and reproducible from the seed alone.
TEST(SimulatorBrushing, StreaksAreLongAlongShortAcrossAndOfFiniteLength) {
  Appearance look;
  look.brushed_angle_deg = 30.0;
  look.brushed_streak_length_um = 1000.0;
  look.brushed_streak_width_um = 30.0;
  const double pitch_um = 9.857 / 2.0;
  const cv::Mat1f field = BrushStreakField(look, 1200, 1600, pitch_um, 7);
  cv::Scalar mean, sigma;
  cv::meanStdDev(field, mean, sigma);
  EXPECT_NEAR(mean[0], 0.0, 1e-3);
  EXPECT_NEAR(sigma[0], 1.0, 1e-3);
  const double dx = std::cos(std::numbers::pi / 6.0), dy = std::sin(std::numbers::pi / 6.0);
  // Along: a quarter of the mean length apart, most pairs lie on the same streak.
  EXPECT_GT(Autocorrelation(field, pitch_um, dx, dy, 250.0), 0.5);
  // Twice the longest streak apart, none do.
  EXPECT_LT(std::abs(Autocorrelation(field, pitch_um, dx, dy, 3000.0)), 0.05);
  // Across: two widths apart, the Gaussian cross-profiles hardly overlap (exp(-5.5)).
  EXPECT_LT(std::abs(Autocorrelation(field, pitch_um, -dy, dx, 60.0)), 0.05);
  // Half a width across, they still do (exp(-0.35)).
  EXPECT_GT(Autocorrelation(field, pitch_um, -dy, dx, 15.0), 0.55);
  EXPECT_EQ(cv::norm(field, BrushStreakField(look, 1200, 1600, pitch_um, 7), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(field, BrushStreakField(look, 1200, 1600, pitch_um, 8), cv::NORM_L1), 0.0);
}

// Through the renderer: the albedo of the raw skin varies by brushed_contrast (relative standard
// deviation), seen as the ratio of the irradiance with and without brushing inside the lines.
TEST(SimulatorBrushing, RenderedContrastIsTheSceneKey) {
  Scene plain;
  plain.device.width_px = 320;
  plain.device.height_px = 240;
  plain.rivet.present = false;
  plain.appearance.skin_finish = Finish::kRaw;
  plain.appearance.raw_speckle_sigma = 0.0;
  plain.appearance.glitter_density = 0.0;
  plain.appearance.brushed_contrast = 0.0;
  plain.appearance.brushed_streak_length_um = 600.0;
  Scene brushed = plain;
  brushed.appearance.brushed_contrast = 0.3;
  RenderOptions options;
  options.keep_raw = true;
  const cv::Mat1f flat = Render(plain, options).irradiance_red,
                  streaked = Render(brushed, options).irradiance_red;
  double max_level = 0.0;
  cv::minMaxLoc(flat, nullptr, &max_level);
  double sum = 0.0, sum_sq = 0.0, n = 0.0;
  for (int v = 0; v < flat.rows; ++v) {
    for (int u = 0; u < flat.cols; ++u) {
      if (flat(v, u) < 0.95 * max_level) continue;  // inside a line
      const double ratio = streaked(v, u) / flat(v, u);
      sum += ratio;
      sum_sq += ratio * ratio;
      n += 1.0;
    }
  }
  ASSERT_GT(n, 10000.0);
  const double mean = sum / n;
  EXPECT_NEAR(mean, 1.0, 0.05);
  EXPECT_NEAR(std::sqrt(sum_sq / n - mean * mean), 0.3, 0.04);
  // The scene keys survive JSON, and the old model stays the default.
  EXPECT_EQ(SceneFromJson(SceneToJson(brushed)).appearance.brushed_streak_length_um, 600.0);
  EXPECT_EQ(Appearance{}.brushed_streak_length_um, 0.0);
  Scene too_short = brushed;
  too_short.appearance.brushed_streak_length_um = 20.0;
  EXPECT_NE(too_short.Check().find("brushed_streak_length_um"), std::string::npos);
}

TEST(SimulatorTruth, TableOneFiguresOfSimpleHeads) {
  Scene flush = PresetScene("flush");
  flush.rivet.impact_roughness_um = 0.0;
  const RivetTruth flat = ComputeRivetTruth(flush);
  EXPECT_NEAR(flat.mean_height_um, 0.0, 1e-9);
  EXPECT_EQ(flat.expected_verdict, "PASS");

  const RivetTruth tilted = ComputeRivetTruth(PresetScene("tilted_head"));
  EXPECT_NEAR(tilted.mean_height_um, 50.0, 0.2);
  EXPECT_NEAR(tilted.max_abs_height_um, 50.0 + std::tan(1.5 * std::numbers::pi / 180.0) * 3000.0, 2.5);
  EXPECT_EQ(tilted.expected_verdict, "FAIL");
  EXPECT_GT(tilted.out_of_tolerance_pct, 0.0);
  EXPECT_LT(tilted.out_of_tolerance_pct, 20.0);

  // A planar head on a 1 m fuselage stands higher, relative to the skin, at its rim.
  Scene fuselage = PresetScene("fuselage");
  fuselage.rivet.impact_roughness_um = 0.0;
  const RivetTruth curved = ComputeRivetTruth(fuselage);
  EXPECT_NEAR(curved.max_abs_height_um - 45.0, 3000.0 * 3000.0 / (2.0 * 1e6), 0.2);
  EXPECT_GT(curved.mean_height_um, 45.0);

  Scene domed = PresetScene("domed");
  domed.rivet.impact_roughness_um = 0.0;
  EXPECT_NEAR(ComputeRivetTruth(domed).mean_height_um, 20.0 + 15.0, 0.2);
}

TEST(SimulatorScene, JsonRoundTripAndStrictReading) {
  for (const std::string& name : PresetNames()) {
    const Scene scene = PresetScene(name);
    EXPECT_EQ(scene.Check(), "") << name;
    const Scene again = SceneFromJson(SceneToJson(scene));
    EXPECT_EQ(SceneToJson(again), SceneToJson(scene)) << name;
  }
  const auto message_of = [](const nlohmann::json& json) {
    try {
      SceneFromJson(json);
    } catch (const core::InvalidInputError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message_of({{"rivet", {{"hieght_um", 5}}}}).find("scene.rivet has an unknown key 'hieght_um'"),
            std::string::npos);
  EXPECT_NE(message_of({{"rivet", {{"height_um", "tall"}}}}).find("scene.rivet.height_um has the wrong type"),
            std::string::npos);
  EXPECT_NE(message_of({{"sensor", {{"colour_bits", 12}}}}).find("colour_bits"), std::string::npos);
  EXPECT_NE(message_of({{"preset", "nope"}}).find("unknown scene preset 'nope'"), std::string::npos);
  const Scene overridden = SceneFromJson({{"preset", "proud_150"}, {"seed", 9}});
  EXPECT_EQ(overridden.rivet.height_um, 150.0);
  EXPECT_EQ(overridden.seed, 9u);
}

TEST(SimulatorCalibrationSet, PillarAndFlatScenesShareTheDevice) {
  CalibrationSetSpec spec =
      CalibrationSetFromJson({{"device", {{"red", {{"theta_deg", 44.0}}}}}, {"seed", 3}});
  EXPECT_EQ(spec.device.red.theta_deg, 44.0);
  const Scene pillars = PillarScene(spec), flat = FlatScene(spec);
  EXPECT_TRUE(pillars.pillars.present);
  EXPECT_FALSE(pillars.rivet.present);
  EXPECT_FALSE(flat.pillars.present);
  EXPECT_EQ(TargetSpecJson(spec.target)["rows"], 4);
  EXPECT_THROW(CalibrationSetFromJson({{"devise", {}}}), core::InvalidInputError);
}

}  // namespace
}  // namespace rivet::sim
