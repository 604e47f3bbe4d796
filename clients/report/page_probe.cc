#include "clients/report/page_probe.h"

#include <regex>

namespace rivet::report {
namespace {

std::string Section(const std::string& html, const std::string& open, const std::string& close) {
  const std::size_t begin = html.find(open);
  if (begin == std::string::npos) return {};
  return html.substr(begin, html.find(close, begin) - begin);
}

}  // namespace

std::vector<std::string> Tags(const std::string& html, const std::string& prefix) {
  std::vector<std::string> tags;
  for (std::size_t at = html.find(prefix); at != std::string::npos; at = html.find(prefix, at + 1)) {
    tags.push_back(html.substr(at, html.find('>', at) - at + 1));
  }
  return tags;
}

std::vector<std::string> Elements(const std::string& html, const std::string& prefix,
                                  const std::string& close) {
  std::vector<std::string> elements;
  for (std::size_t at = html.find(prefix); at != std::string::npos; at = html.find(prefix, at + 1)) {
    elements.push_back(html.substr(at, html.find(close, at) - at));
  }
  return elements;
}

std::string AttrOf(const std::string& tag, const std::string& name) {
  std::smatch match;
  if (!std::regex_search(tag, match, std::regex(" " + name + "=\"([^\"]*)\"")))
    return "<missing " + name + ">";
  return match[1];
}

double NumberAttr(const std::string& tag, const std::string& name) { return std::stod(AttrOf(tag, name)); }

std::string SvgOf(const std::string& html, const std::string& id) {
  return Section(html, "<svg id=\"" + id + "\"", "</svg>");
}

std::string TableOf(const std::string& html, const std::string& id) {
  return Section(html, "<table id=\"" + id + "\"", "</table>");
}

std::string FieldText(const std::string& html, const std::string& field) {
  std::smatch match;
  if (!std::regex_search(html, match, std::regex("<td data-field=\"" + field + "\"[^>]*>([^<]*)</td>"))) {
    return "<missing " + field + ">";
  }
  return match[1];
}

}  // namespace rivet::report
