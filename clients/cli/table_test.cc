#include "clients/cli/table.h"

#include <gtest/gtest.h>

namespace rivet::client {
namespace {

TEST(Table, AlignsColumnsAndRightAlignsNumbers) {
  Table table({"rivet", "mean_um"});
  table.Add({"R1", "3.25"});
  table.Add({"R1000", "-140.50"});
  EXPECT_EQ(table.Text(),
            "rivet  mean_um\n"
            "R1        3.25\n"
            "R1000  -140.50\n");
}

TEST(Table, CsvQuotesWhatNeedsQuoting) {
  Table table({"part", "reason"});
  table.Add({"P-1", "a verified point is out of tolerance, by more than U"});
  table.Add({"P \"2\"", "line\nbreak"});
  EXPECT_EQ(table.Csv(),
            "part,reason\r\n"
            "P-1,\"a verified point is out of tolerance, by more than U\"\r\n"
            "\"P \"\"2\"\"\",\"line\nbreak\"\r\n");
}

TEST(Table, FormatsAreParsedStrictly) {
  EXPECT_EQ(ParseTableFormat("csv"), TableFormat::kCsv);
  EXPECT_THROW(ParseTableFormat("xlsx"), std::invalid_argument);
}

}  // namespace
}  // namespace rivet::client
