#include "server/logging.h"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <string>

#include "server/request_id.h"

namespace rivet::server {
namespace {

TEST(Logging, TheCallsRequestIdIsAFieldOfEachLineWhileItsScopeLasts) {
  for (const std::string format : {"text", "json"}) {
    ConfigureLogging("info", format);
    ::testing::internal::CaptureStderr();
    {
      const ScopedRequestId scope("order-77\"x");
      spdlog::info("rpc=Measure in call");
    }
    spdlog::info("outside");
    const std::string lines = ::testing::internal::GetCapturedStderr();
    const std::string expected = format == "json"
                                     ? R"("request_id":"order-77\"x","msg":"rpc=Measure in call")"
                                     : "request_id=order-77\"x rpc=Measure in call";
    EXPECT_NE(lines.find(expected), std::string::npos) << format << ": " << lines;
    EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 2) << lines;
    EXPECT_EQ(lines.find("request_id", lines.find("outside") - 40), std::string::npos) << lines;
  }
  ConfigureLogging("info", "text");
}

}  // namespace
}  // namespace rivet::server
