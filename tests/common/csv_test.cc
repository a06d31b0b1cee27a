#include "ampc/common/csv.h"

#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

using Fields = std::vector<std::string>;

TEST(CsvTest, QuotesOnlyWhatMustBeQuoted) {
  EXPECT_EQ(CsvLine({"a", "1.5", ""}), "a,1.5,");
  EXPECT_EQ(CsvField("x,y"), "\"x,y\"");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvField("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(CsvField(" padded"), "\" padded\"");
}

TEST(CsvTest, WhatIsWrittenReadsBack) {
  const Fields f = {"plain", "x,y", "say \"hi\"", "two\nlines", " padded ", "", "cr\r"};
  EXPECT_EQ(SplitCsvLine(CsvLine(f)), f);
}

TEST(CsvTest, ReadsRecordsAcrossLinesAndSkipsBlankOnes) {
  std::istringstream in("t, u\r\n\n0,\"a\nb\"\n  \n1,2");
  CsvReader csv(in, "f.csv");
  Fields f;
  ASSERT_TRUE(csv.Next(&f));
  EXPECT_EQ(f, (Fields{"t", "u"}));
  EXPECT_EQ(csv.line(), 1);
  ASSERT_TRUE(csv.Next(&f));
  EXPECT_EQ(f, (Fields{"0", "a\nb"}));
  EXPECT_EQ(csv.line(), 3);
  EXPECT_TRUE(csv.ended());
  const std::size_t whole = csv.offset();
  ASSERT_TRUE(csv.Next(&f));
  EXPECT_EQ(f, (Fields{"1", "2"}));
  EXPECT_EQ(csv.line(), 6);
  EXPECT_FALSE(csv.ended());  // no line break after the last record
  EXPECT_EQ(whole, std::string("t, u\r\n\n0,\"a\nb\"\n").size());
  EXPECT_FALSE(csv.Next(&f));
}

TEST(CsvTest, AnOpenQuoteNamesItsLine) {
  std::istringstream in("a\n\"b,c\n");
  CsvReader csv(in, "f.csv");
  Fields f;
  ASSERT_TRUE(csv.Next(&f));
  try {
    csv.Next(&f);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "f.csv");
    EXPECT_EQ(e.field(), "line 2");
  }
}

TEST(CsvTest, NumbersAreWholeAndFinite) {
  EXPECT_EQ(CsvNumber("-1.5e3", "f.csv", "u", "line 2"), -1500.0);
  for (const std::string bad : {"", "1.5x", "nan", "inf", "1e999", " 1", "one"}) {
    try {
      CsvNumber(bad, "f.csv", "u", "line 2");
      ADD_FAILURE() << "'" << bad << "' read as a number";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "f.csv");
      EXPECT_EQ(e.field(), "u");
      EXPECT_EQ(e.problem(), "'" + bad + "' is not a finite number at line 2");
    }
  }
  EXPECT_FALSE(ParseFiniteNumber("0x").has_value());
  EXPECT_EQ(ParseFiniteNumber("4e-320").value_or(0.0) > 0.0,
            true);  // subnormal: a number
}

}  // namespace
}  // namespace ampc
