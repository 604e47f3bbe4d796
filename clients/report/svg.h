#pragma once
// The drawing helpers of the part report's inline SVG charts (clients/report/part_report.cc,
// control_chart_svg.cc): numbers as the page shows them and as its data-* attributes carry them,
// escaped attributes, and the few SVG elements the charts are made of.
#include <google/protobuf/timestamp.pb.h>

#include <string>

namespace rivet::report::svg {

// Every chart is drawn in a 760-unit-wide viewBox and scaled by CSS to the page's width.
inline constexpr double kChartWidth = 760.0;
inline constexpr double kMarginLeft = 60.0;
inline constexpr double kMarginRight = 20.0;
inline constexpr double kMarginTop = 20.0;
inline constexpr double kMarginBottom = 50.0;
inline constexpr double kPlotWidth = kChartWidth - kMarginLeft - kMarginRight;

// `decimals` after the point; "n/a" for a value that is not finite.
std::string Number(double value, int decimals);
// Coordinates in the SVG: one decimal is below a screen pixel.
std::string Coord(double value);
// A machine-readable value for data-* attributes: enough digits to compare with the input.
std::string Raw(double value);
// ` name="value"`, the value escaped.
std::string Attr(const char* name, const std::string& value);
double Seconds(const google::protobuf::Timestamp& time);

// Linear map from a value interval onto a drawing interval; a degenerate interval maps to its
// drawing interval's middle.
struct Scale {
  double from_lo, from_hi, to_lo, to_hi;
  double operator()(double value) const {
    if (from_hi == from_lo) return (to_lo + to_hi) / 2.0;
    return to_lo + (value - from_lo) * (to_hi - to_lo) / (from_hi - from_lo);
  }
};

std::string Text(double x, double y, const std::string& text, const char* anchor = "middle",
                 const char* css_class = "label");
std::string Line(double x1, double y1, double x2, double y2, const char* css_class,
                 const std::string& extra = {});
// <svg> of the chart width and `height`, with `attributes` (id or class) and an accessible label.
std::string SvgOpen(const std::string& attributes, double height, const std::string& label);

}  // namespace rivet::report::svg
