#pragma once
// The picture of a measurement, as the paper's Figure 10: skin points green, rivet points
// within tolerance red, out of tolerance blue, rejected ones grey; arrows (yellow) from each
// rivet point's theoretical node to where it was measured; the head's circle faint; a legend
// with the verdict and the numbers.
#include <opencv2/core.hpp>

#include "core/image/frame.h"
#include "core/pipeline.h"

namespace rivet::core {

// An 8-bit BGR image of the frame with the measurement drawn on it.
cv::Mat DrawOverlay(const ColourFrame& frame, const MeasurementResult& result);

}  // namespace rivet::core
