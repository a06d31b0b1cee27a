// The `claims:` section of the study configuration: the margins of practical equivalence
// the report judges the claims with, read, checked and written back.

#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {
namespace {

TEST(ClaimsConfigTest, MarginsAreReadOverTheDefaultsAndWrittenBack) {
  const StudyConfig defaults;
  EXPECT_DOUBLE_EQ(defaults.claims.margins.iae_x, 0.05);
  EXPECT_DOUBLE_EQ(defaults.claims.margins.isci, 0.10);
  const StudyConfig c =
      ParseStudyConfig("claims: {margins: {iae_x: 0.02, isci: 0.2}}\n", "c.yaml");
  EXPECT_DOUBLE_EQ(c.claims.margins.iae_x, 0.02);
  EXPECT_DOUBLE_EQ(c.claims.margins.isci, 0.2);
  EXPECT_DOUBLE_EQ(c.claims.margins.ise_x, defaults.claims.margins.ise_x);
  EXPECT_DOUBLE_EQ(c.claims.margins.payload_iae_x, defaults.claims.margins.payload_iae_x);
  EXPECT_FALSE(c == defaults);
  // config.yaml carries the section: read back, the same configuration.
  const std::string yaml = StudyConfigYaml(c);
  EXPECT_NE(yaml.find("claims:\n  margins: {iae_x: 0.02"), std::string::npos) << yaml;
  EXPECT_TRUE(ParseStudyConfig(yaml, "back.yaml") == c);
}

TEST(ClaimsConfigTest, UnknownKeysAndMarginsOutsideZeroToOneAreRefused) {
  for (const char* bad :
       {"claims: {margin: {iae_x: 0.1}}\n", "claims: {margins: {iae: 0.1}}\n",
        "claims: {margins: {iae_x: -0.1}}\n", "claims: {margins: {isci: 1.5}}\n",
        "claims: {margins: {ise_x: fast}}\n"}) {
    try {
      ParseStudyConfig(bad, "c.yaml");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "c.yaml");
      EXPECT_EQ(e.field().rfind("claims", 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace ampc
