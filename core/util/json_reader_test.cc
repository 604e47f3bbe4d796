// ReadJsonFile: every refusal of nlohmann's parser is the file's fault, said as such.
#include "core/util/json_reader.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "tests/test_util.h"

namespace rivet::core {
namespace {

std::string RefusalOf(const std::string& path) {
  try {
    ReadJsonFile(path, "scene");
  } catch (const InvalidInputError& error) {
    return error.what();
  }
  ADD_FAILURE() << path << " was read";
  return {};
}

TEST(ReadJsonFile, RefusesMissingFilesBadSyntaxAndNumbersNoDoubleHolds) {
  const testing::TempDir dir;
  const std::string missing = (dir.path() / "missing.json").string();
  EXPECT_EQ(RefusalOf(missing), "cannot open scene file '" + missing + "'");

  const std::string syntax = (dir.path() / "syntax.json").string();
  std::ofstream(syntax) << R"({"seed": 1,})";
  EXPECT_NE(RefusalOf(syntax).find("scene file '" + syntax + "' is not valid JSON"), std::string::npos);

  // nlohmann's out_of_range (406), not a parse_error: it used to escape the file loaders.
  const std::string overflow = (dir.path() / "overflow.json").string();
  std::ofstream(overflow) << R"({"seed": 1e999})";
  const std::string message = RefusalOf(overflow);
  EXPECT_NE(message.find("is not valid JSON"), std::string::npos) << message;
  EXPECT_NE(message.find("number overflow"), std::string::npos) << message;

  const std::string good = (dir.path() / "good.json").string();
  std::ofstream(good) << R"({"seed": 1e300})";
  EXPECT_DOUBLE_EQ(ReadJsonFile(good, "scene").at("seed").get<double>(), 1e300);
}

}  // namespace
}  // namespace rivet::core
