// rivetweb's pages in headless Chromium, clicked through as a quality engineer would: the built
// rivetd holds records stored through Measure, the built rivetweb serves them, and Chromium
// (DevTools protocol over a pipe: real mouse clicks and typing) opens the parts, clicks the
// part, clicks a rivet on the part map, sees its measurements with their overlays, goes back,
// types a programme filter and applies it, and sees a new measurement appear without a reload.
// What each page shows is checked against the records rivetd stored; a screenshot is checked for
// the map's markers where the page says they are.
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <nlohmann/json.hpp>

#include <cstdio>

#include "clients/report/page_probe.h"
#include "tests/integration/chromium.h"
#include "tests/integration/server_process.h"
#include "tests/integration/web_process.h"
#include "tests/integration/web_records.h"

namespace rivet::testing {
namespace {

using report::AttrOf;
using report::Tags;

std::string Tail(const std::string& text) {
  return text.size() > 3000 ? text.substr(text.size() - 3000) : text;
}

// A JavaScript (and JSON) string literal of `text`.
std::string Quoted(const std::string& text) { return nlohmann::json(text).dump(); }

std::string Verdict(const rivet::v1::MeasurementRecord& record) {
  return rivet::v1::MeasurementResult::Verdict_Name(record.result().verdict());
}

std::string OneDecimal(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", value);
  return text;
}

// The text of the first element `selector` matches, as the page shows it.
std::string TextOf(BrowserSession& browser, const std::string& selector) {
  return browser.Evaluate("(document.querySelector(" + Quoted(selector) + ") || {}).textContent || null");
}

class WebInBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = FindChromium();
    ASSERT_FALSE(chromium_.empty())
        << "chromium is not on PATH: run `make deps` (docker/packages.txt lists it)";
    server_ = std::make_unique<ServerProcess>(std::vector<std::string>{"--archive-images"});
    client::ClientOptions options;
    options.address = server_->address();
    options.timeout_s = 120.0;
    client_ = std::make_unique<client::RivetClient>(options);
    ASSERT_NO_FATAL_FAILURE(StoreWebRecords(*client_, records_));
    web_ = std::make_unique<WebProcess>(server_->address(), std::vector<std::string>{"--poll-s", "1"});
  }

  // Waits until the page at `path` has rendered its data (or says why not).
  void ExpectReady(BrowserSession& browser, const std::string& path, const std::string& condition) {
    ASSERT_TRUE(browser.WaitFor("location.pathname === " + Quoted(path) +
                                " && document.body.dataset.state === 'ready' && (" + condition + ")"))
        << "page " << path << " not ready; error shown: " << TextOf(browser, "#error") << "\n"
        << Tail(browser.Dom()) << Tail(browser.Log());
  }

  std::filesystem::path chromium_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<client::RivetClient> client_;
  WebRecords records_;
  std::unique_ptr<WebProcess> web_;
};

TEST_F(WebInBrowser, PartToRivetToFilterShowsTheStoredRecords) {
  const std::vector<rivet::v1::MeasurementRecord>& stored = records_.stored;
  BrowserSession browser(chromium_, 1280, 1400);
  const std::string part_row = "tr.part[data-part=\"" + records_.part + "\"]";

  // The parts: this part with its current counts (R01 re-measured counts once).
  browser.Navigate(web_->url() + "/");
  ASSERT_NO_FATAL_FAILURE(
      ExpectReady(browser, "/", "document.querySelector('" + part_row + "')?.dataset.counts === 'filled'"));
  EXPECT_EQ(TextOf(browser, part_row + " td[data-field=pass]"), "\"2\"");
  EXPECT_EQ(TextOf(browser, part_row + " td[data-field=fail]"), "\"1\"");
  // The header says whom rivetd takes the browser for and the role it gives it (GET
  // /api/v1/server): without certificates, rivetweb's own connection on this host.
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/", "document.getElementById('identity').dataset.role"));
  EXPECT_EQ(nlohmann::json::parse(TextOf(browser, "#identity")).get<std::string>(),
            "anonymous@127.0.0.1 \u00b7 admin");

  // Click the part: its statistics and the map, one marker a rivet with its stored verdict.
  browser.Click(part_row + " a.part-link");
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/part", "document.querySelector('#part-map')"));
  std::string dom = browser.Dom();
  EXPECT_EQ(report::FieldText(dom, "rivets_measured"), "3");
  const std::vector<std::string> markers = Tags(report::SvgOf(dom, "part-map"), "<circle class=\"marker\"");
  ASSERT_EQ(markers.size(), 3u) << Tail(dom);
  for (const std::string& marker : markers) {
    const std::string rivet = AttrOf(marker, "data-rivet-id");
    // The current result of each: the last stored of its serial and rivet.
    const rivet::v1::MeasurementRecord* current = nullptr;
    for (const auto& record : stored) {
      if (record.context().rivet_id() == rivet &&
          record.context().aircraft_serial() == AttrOf(marker, "data-serial"))
        current = &record;
    }
    ASSERT_NE(current, nullptr) << marker;
    EXPECT_EQ(AttrOf(marker, "data-status"), Verdict(*current)) << marker;
  }

  // A screenshot: where the page draws R02's marker (FAIL) the picture is its red.
  const std::filesystem::path png = BinaryDir().parent_path() / "web-part-screenshot.png";
  const std::string marker_r02 = "circle.marker[data-rivet-id=R02]";
  const nlohmann::json centre = nlohmann::json::parse(browser.Evaluate(
      "(() => { const e = document.querySelector('" + marker_r02 +
      "'); e.scrollIntoView({block: 'center'});"
      " const r = e.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()"));
  browser.Screenshot(png);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty());
  const cv::Vec3b pixel = picture.at<cv::Vec3b>(static_cast<int>(centre[1].get<double>()),
                                                static_cast<int>(centre[0].get<double>()));
  EXPECT_NEAR(pixel[2], 0xc6, 12) << "red";  // #c62828, BGR in OpenCV
  EXPECT_NEAR(pixel[1], 0x28, 12) << "green";
  EXPECT_NEAR(pixel[0], 0x28, 12) << "blue";
  std::printf("screenshot: %s\n", png.c_str());

  // Click R01 of the first aircraft on the map: its two measurements, newest first, each with
  // the stored values, device, calibration version and its overlay.
  browser.Click("circle.marker[data-rivet-id=R01][data-serial=\"" + records_.serial_a + "\"]");
  ASSERT_NO_FATAL_FAILURE(
      ExpectReady(browser, "/rivet", "document.querySelectorAll('section.measurement').length"));
  dom = browser.Dom();
  const std::vector<std::string> sections = Tags(dom, "<section class=\"measurement\"");
  ASSERT_EQ(sections.size(), 2u) << Tail(dom);
  EXPECT_EQ(AttrOf(sections[0], "data-result-id"), stored[3].result_id());
  EXPECT_EQ(AttrOf(sections[1], "data-result-id"), stored[0].result_id());
  const std::string newest = "section.measurement[data-result-id=\"" + stored[3].result_id() + "\"] ";
  EXPECT_EQ(TextOf(browser, newest + "td[data-field=mean_um]"),
            Quoted(OneDecimal(stored[3].result().mean_height_um())));
  EXPECT_EQ(TextOf(browser, newest + "td[data-field=device]"), Quoted(records_.device));
  EXPECT_EQ(TextOf(browser, newest + "td[data-field=calibration_version]"), "\"1\"");
  EXPECT_TRUE(browser.WaitFor(
      "[...document.querySelectorAll('img.overlay')].every(i => i.complete && i.naturalWidth > 0)",
      std::chrono::seconds(120)))
      << "the overlays did not load";
  EXPECT_EQ(browser.Evaluate("document.querySelectorAll('" + newest + "svg.height-map circle').length > 50"),
            "true");
  const std::filesystem::path rivet_png = BinaryDir().parent_path() / "web-rivet-screenshot.png";
  browser.Evaluate("window.scrollTo(0, 0)");
  browser.Screenshot(rivet_png);
  std::printf("screenshot: %s\n", rivet_png.c_str());

  // Back to the part, type a programme filter and apply it: the URL says it, and only the
  // A320's rivet is left.
  browser.Click("#back-to-part");
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/part", "document.querySelector('#part-map')"));
  browser.Type("input[name=program]", "A320");
  browser.Click("#apply");
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/part",
                                      "location.search.includes('program=A320') && "
                                      "document.querySelectorAll('tr.rivet').length === 1"));
  dom = browser.Dom();
  const std::vector<std::string> rows = Tags(report::TableOf(dom, "rivets"), "<tr class=\"rivet\"");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(AttrOf(rows[0], "data-serial"), records_.serial_b);
  EXPECT_EQ(AttrOf(rows[0], "data-rivet-id"), "R03");
  EXPECT_EQ(browser.Evaluate("document.querySelector('input[name=program]').value"), "\"A320\"");

  // New data appears without a reload (the page polls every second here).
  browser.Evaluate("window.notReloaded = true");
  ASSERT_NO_FATAL_FAILURE(MeasureMore(*client_, records_, "R04", 250.0, 150.0));
  EXPECT_TRUE(browser.WaitFor("window.notReloaded && document.querySelectorAll('tr.rivet').length === 2"))
      << Tail(browser.Dom());

  // The devices: this one with its one calibration version, active; click its results chart:
  // one point per stored result of the device, with the server's centre line and limits.
  browser.Click("#nav-devices");
  const std::string device_row = "tr.device[data-key=\"" + records_.device + "\"]";
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/devices", "document.querySelector('" + device_row + "')"));
  dom = browser.Dom();
  const std::vector<std::string> devices =
      Tags(dom, "<tr class=\"device\" data-key=\"" + records_.device + "\"");
  ASSERT_EQ(devices.size(), 1u) << Tail(dom);
  EXPECT_EQ(browser.Evaluate("document.querySelector('" + device_row + " td.device-check').dataset.check"),
            "\"not-gated\"");
  EXPECT_EQ(
      browser.Evaluate("[...document.querySelectorAll('" + device_row +
                       " span.calibration')].map(c => c.dataset.version + ':' + c.dataset.active).join()"),
      "\"1:true\"");
  browser.Click(device_row + " a.results-chart");
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/chart", "document.querySelector('figure.control-chart')"));
  dom = browser.Dom();
  EXPECT_EQ(Tags(dom, "<circle class=\"chart-point\"").size(), stored.size());
  EXPECT_EQ(Tags(dom, "<line class=\"control-limit\"").size(), 2u);
}

std::string Fixed(double value, int decimals) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

// The type 1 study page: a reference rivet's 25 readings against the reference +- 10 % of T,
// and the figures rivetd computes for them (GetType1Study), at the URL a colleague is sent.
TEST_F(WebInBrowser, Type1StudyPageShowsRivetdsFigures) {
  const std::string study = "T1-" + records_.part;
  ASSERT_NO_FATAL_FAILURE(MeasureType1Study(*client_, records_, study, 25));
  rivet::v1::GetType1StudyRequest request;
  request.set_study_id(study);
  request.set_reference_um(0.0);
  request.set_tolerance_width_um(200.0);
  rivet::v1::Type1Study expected;
  const grpc::Status status =
      client_->statistics().GetType1Study(client_->NewContext().get(), request, &expected);
  ASSERT_TRUE(status.ok()) << status.error_message();

  BrowserSession browser(chromium_, 1280, 1400);
  browser.Navigate(web_->url() + "/study?study=" + httplib::detail::encode_query_param(study) +
                   "&reference_um=0&tolerance_width_um=200");
  ASSERT_NO_FATAL_FAILURE(ExpectReady(browser, "/study", "document.querySelector('table#type1')"));
  EXPECT_EQ(TextOf(browser, "#title"), Quoted("Type 1 study " + study));
  EXPECT_EQ(TextOf(browser, "tr[data-figure=count] td.number"), "\"25\"");
  EXPECT_EQ(TextOf(browser, "tr[data-figure=cg] td.number"), Quoted(Fixed(expected.cg(), 2)));
  EXPECT_EQ(TextOf(browser, "tr[data-figure=cgk] td.number"), Quoted(Fixed(expected.cgk(), 2)));
  EXPECT_EQ(TextOf(browser, "tr[data-figure=stddev] td.number"),
            Quoted(Fixed(expected.stddev_um(), 4) + " um"));
  EXPECT_EQ(browser.Evaluate("document.querySelector('.type1-verdict').dataset.capable"),
            Quoted(expected.capable() ? "true" : "false"));
  const std::string dom = browser.Dom();
  EXPECT_EQ(Tags(dom, "<circle class=\"chart-point\"").size(), 25u);
  // The band: reference +- K/200 T = +- 20 um.
  EXPECT_EQ(
      browser.Evaluate("[...document.querySelectorAll('.type1-chart line')].map(l => l.dataset.um).join()"),
      "\"0,20,-20\"");
  const std::filesystem::path png = BinaryDir().parent_path() / "web-type1-screenshot.png";
  browser.Screenshot(png);
  std::printf("screenshot: %s\n", png.c_str());
}

}  // namespace
}  // namespace rivet::testing
