#include "clients/report/svg.h"

#include <cmath>
#include <cstdio>

#include "clients/report/part_report.h"

namespace rivet::report::svg {

std::string Number(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

std::string Coord(double value) { return Number(value, 1); }

std::string Raw(double value) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.10g", value);
  return text;
}

std::string Attr(const char* name, const std::string& value) {
  return std::string(" ") + name + "=\"" + EscapeHtml(value) + "\"";
}

double Seconds(const google::protobuf::Timestamp& time) { return time.seconds() + time.nanos() * 1e-9; }

std::string Text(double x, double y, const std::string& text, const char* anchor, const char* css_class) {
  return "<text" + Attr("class", css_class) + Attr("x", Coord(x)) + Attr("y", Coord(y)) +
         Attr("text-anchor", anchor) + ">" + EscapeHtml(text) + "</text>";
}

std::string Line(double x1, double y1, double x2, double y2, const char* css_class,
                 const std::string& extra) {
  return "<line" + Attr("class", css_class) + Attr("x1", Coord(x1)) + Attr("y1", Coord(y1)) +
         Attr("x2", Coord(x2)) + Attr("y2", Coord(y2)) + extra + "/>";
}

std::string SvgOpen(const std::string& attributes, double height, const std::string& label) {
  return "<svg" + attributes + Attr("viewBox", "0 0 " + Coord(kChartWidth) + " " + Coord(height)) +
         Attr("role", "img") + Attr("aria-label", label) + ">";
}

}  // namespace rivet::report::svg
