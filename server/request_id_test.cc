#include "server/request_id.h"

#include <gtest/gtest.h>

#include <string>

namespace rivet::server {
namespace {

TEST(RequestId, PrintableAndBounded) {
  EXPECT_EQ(RequestIdProblem("order-77/R12:a.b_c+d=e@f"), "");
  EXPECT_EQ(RequestIdProblem(std::string(kMaxRequestIdBytes, 'x')), "");
  EXPECT_NE(RequestIdProblem(""), "");
  EXPECT_NE(RequestIdProblem(std::string(kMaxRequestIdBytes + 1, 'x')).find("129 bytes"), std::string::npos);
  EXPECT_NE(RequestIdProblem("two words").find("byte 3"), std::string::npos);
  EXPECT_NE(RequestIdProblem("line\nbreak"), "");
  EXPECT_NE(RequestIdProblem("caf\xc3\xa9"), "");
  EXPECT_NE(NewUuid(), NewUuid());
  EXPECT_EQ(RequestIdProblem(NewUuid()), "");
}

}  // namespace
}  // namespace rivet::server
