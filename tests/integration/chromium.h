#pragma once
// Headless Chromium (Debian's `chromium`, listed in docker/packages.txt) for the tests that
// look at a page the way a person's browser does: the DOM after loading, and a screenshot.
// Each run gets a fresh profile and HOME in a temporary folder (Chromium writes both), a
// process group of its own, and a time limit after which the whole group is killed.
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace rivet::testing {

// The `chromium` on PATH; empty when there is none (the test then fails, naming `make deps`).
std::filesystem::path FindChromium();

struct BrowserRun {
  int exit_code = -1;
  bool timed_out = false;
  std::string stdout_text;
  std::string log;  // stderr: Chromium's own messages, for the failure message
};

class HeadlessChromium {
 public:
  explicit HeadlessChromium(std::filesystem::path binary);

  // The DOM after `page` (a local file) loaded, serialised as HTML.
  BrowserRun DumpDom(const std::filesystem::path& page,
                     std::chrono::seconds limit = std::chrono::seconds(20));
  // A PNG of the top `width_px` x `height_px` of the page.
  BrowserRun Screenshot(const std::filesystem::path& page, const std::filesystem::path& png, int width_px,
                        int height_px, std::chrono::seconds limit = std::chrono::seconds(20));

 private:
  BrowserRun Run(std::vector<std::string> extra_args, const std::filesystem::path& page,
                 std::chrono::seconds limit);

  std::filesystem::path binary_;
  TempDir home_;
  int runs_ = 0;
};

}  // namespace rivet::testing
