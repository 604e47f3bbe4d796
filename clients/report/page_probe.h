#pragma once
// Reading a part-report page back, for the tests: the page as rendered (RenderPartReport) and
// the DOM a browser serialises (chromium --dump-dom) both write each element's attributes in
// source order within double quotes, so simple scans suffice and no HTML parser is needed.
#include <string>
#include <vector>

namespace rivet::report {

// The opening tags that start with `prefix`, e.g. "<circle class=\"point\"", in page order.
std::vector<std::string> Tags(const std::string& html, const std::string& prefix);
// The elements that start with `prefix`, each up to the first `close` after it (e.g. the
// figures "<figure class=\"control-chart\"" ... "</figure>"), in page order.
std::vector<std::string> Elements(const std::string& html, const std::string& prefix,
                                  const std::string& close);
// The value of attribute `name` in one opening tag, or "<missing NAME>".
std::string AttrOf(const std::string& tag, const std::string& name);
double NumberAttr(const std::string& tag, const std::string& name);
// The text from <svg id="ID" (or <table id="ID") to its closing tag; empty when absent.
std::string SvgOf(const std::string& html, const std::string& id);
std::string TableOf(const std::string& html, const std::string& id);
// The text of the summary's <td data-field="FIELD">, or "<missing FIELD>".
std::string FieldText(const std::string& html, const std::string& field);

}  // namespace rivet::report
