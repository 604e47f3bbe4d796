#pragma once
// The projected grid of one projector on a flat plate, from one colour channel (DEVICE.md
// section 4, the paper's Fourier method made sub-bin accurate):
//   1. the grid's support (where the channel is bright) gives a window inside the grid;
//   2. the FFT of the Hann-windowed channel gives the two line families' spatial frequencies
//      to the nearest bin;
//   3. each is refined to a small fraction of a bin by maximising the magnitude of the
//      windowed DFT over continuous frequency (parabolic steps on the log magnitude);
//   4. the frequency matrix K = [k_a; k_b] factors as (p / s) R(beta) diag(cos theta, 1)
//      R(phi)^T, which gives theta (from the ratio of the two line spacings, independent of
//      p and s), phi and beta (from the orientation), and p / s.
// The lattice vectors of the crossings are the columns of K^-1. The uncertainty of each value
// is estimated from the scatter of the same estimate on the four quadrants of the window.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <complex>
#include <string>

namespace rivet::core {

struct LineFamilies {
  // Spatial frequencies in cycles per colour pixel; family a: the lines across the azimuth.
  Eigen::Vector2d k_a = Eigen::Vector2d::Zero();
  Eigen::Vector2d k_b = Eigen::Vector2d::Zero();
  // Line centres lie where k . x - phase is an integer (x in continuous pixel coordinates).
  double phase_a = 0.0;
  double phase_b = 0.0;
  // Strength of each family relative to the spectrum's noise floor.
  double snr_a = 0.0;
  double snr_b = 0.0;
  cv::Rect window;
};

struct GridAngles {
  double theta_deg = 0.0;
  double phi_deg = 0.0;
  double beta_deg = 0.0;
  double pitch_over_period = 0.0;  // p / s
};

// Finds the window inside the grid of a single-projector channel: where the (binarised,
// closed) channel is bright, shrunk by `margin_px`. Throws InvalidInputError when there is no
// grid ("no grid in the red channel").
cv::Rect GridWindow(const cv::Mat1f& channel, double margin_px, const std::string& what);

// Estimates both line families inside `window`. `phi_hint_deg` (within +-45 deg of the true
// azimuth) decides which family is which and the signs of the frequencies.
LineFamilies EstimateLineFamilies(const cv::Mat1f& channel, const cv::Rect& window, double phi_hint_deg,
                                  const std::string& what);

// Refines given families on another window (used for the quadrant uncertainty).
LineFamilies RefineLineFamilies(const cv::Mat1f& channel, const cv::Rect& window, const LineFamilies& start);

GridAngles AnglesFromFamilies(const LineFamilies& families, double phi_hint_deg);

// Crossing lattice vectors (columns of K^-1) and one crossing near the window centre.
void LatticeFromFamilies(const LineFamilies& families, Eigen::Vector2d& lattice_a, Eigen::Vector2d& lattice_b,
                         Eigen::Vector2d& origin);

// The windowed (Hann) DFT of `channel` inside `window` at frequency k (cycles per pixel).
std::complex<double> WindowedDft(const cv::Mat1f& channel, const cv::Rect& window, const Eigen::Vector2d& k);

// The paper's binarisation threshold: 75 % of the mean of the pixels above the 75th percentile.
double PaperThreshold(const cv::Mat1f& channel);

// Width of each family's lines across the lines, in pixels, from the channel folded modulo
// the lattice (half-maximum of the mean profile), sampled where the other family is dark.
void LineWidthsPx(const cv::Mat1f& channel, const LineFamilies& families, double& width_a_px,
                  double& width_b_px);

}  // namespace rivet::core
