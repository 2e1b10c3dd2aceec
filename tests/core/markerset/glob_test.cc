#include "core/markerset/glob.h"

#include <gtest/gtest.h>

namespace mimic {
namespace {

TEST(Glob, LiteralsMatchOnlyThemselves) {
  EXPECT_TRUE(GlobMatch("PELO", "PELO"));
  EXPECT_FALSE(GlobMatch("PELO", "PELOX"));
  EXPECT_FALSE(GlobMatch("PELO", "PEL"));
  EXPECT_FALSE(GlobMatch("pelo", "PELO"));  // case-sensitive
}

TEST(Glob, StarMatchesAnyRunIncludingEmpty) {
  EXPECT_TRUE(GlobMatch("*Angles", "LHipAngles"));
  EXPECT_TRUE(GlobMatch("*Angles", "Angles"));
  EXPECT_FALSE(GlobMatch("*Angles", "LHipAngle"));
  EXPECT_TRUE(GlobMatch("Centre*", "CentreOfMassFloor"));
  EXPECT_TRUE(GlobMatch("*", ""));
  EXPECT_TRUE(GlobMatch("a*b*c", "aXXbYYbc"));
  EXPECT_FALSE(GlobMatch("a*b*c", "aXXbYYb"));
  EXPECT_TRUE(GlobMatch("**x", "x"));
}

TEST(Glob, QuestionMarkMatchesExactlyOneCharacter) {
  EXPECT_TRUE(GlobMatch("L?HD", "LFHD"));
  EXPECT_FALSE(GlobMatch("L?HD", "LHD"));
  EXPECT_FALSE(GlobMatch("L?HD", "LFFHD"));
}

TEST(Glob, BracketsSetsRangesAndNegation) {
  EXPECT_TRUE(GlobMatch("PEL[OALP]", "PELA"));
  EXPECT_FALSE(GlobMatch("PEL[OALP]", "PELX"));
  EXPECT_TRUE(GlobMatch("[LR]TI[OALP]", "RTIP"));
  EXPECT_FALSE(GlobMatch("[LR]TI[OALP]", "LTIB"));  // the tibia marker is not a model output
  EXPECT_TRUE(GlobMatch("x[0-9]", "x7"));
  EXPECT_FALSE(GlobMatch("x[0-9]", "xa"));
  EXPECT_TRUE(GlobMatch("x[!0-9]", "xa"));
  EXPECT_FALSE(GlobMatch("x[!0-9]", "x5"));
  EXPECT_TRUE(GlobMatch("x[^0-9]", "xa"));
  EXPECT_TRUE(GlobMatch("[]]", "]"));
  EXPECT_TRUE(GlobMatch("[a-]", "-"));
  EXPECT_TRUE(GlobMatch("[*]*", "*113"));
}

TEST(Glob, BackslashEscapesAWildcard) {
  EXPECT_TRUE(GlobMatch("\\*[0-9]*", "*0"));
  EXPECT_TRUE(GlobMatch("\\*[0-9]*", "*152"));
  EXPECT_FALSE(GlobMatch("\\*[0-9]*", "T10"));  // a plain `*0` would swallow T10
  EXPECT_TRUE(GlobMatch("*0", "T10"));
  EXPECT_TRUE(GlobMatch("a\\?", "a?"));
  EXPECT_FALSE(GlobMatch("a\\?", "ab"));
}

TEST(Glob, MalformedPatternsAreReportedAndMatchNothing) {
  EXPECT_EQ(GlobError("ok*"), "");
  EXPECT_EQ(GlobError(""), "empty pattern");
  EXPECT_EQ(GlobError("[ab"), "unterminated '['");
  EXPECT_EQ(GlobError("ab\\"), "trailing '\\'");
  EXPECT_FALSE(GlobMatch("[ab", "[ab"));
  EXPECT_FALSE(GlobMatch("", ""));
}

}  // namespace
}  // namespace mimic
