// yaml::LoadText and yaml::LoadFile: one document, no key twice in a mapping, at any
// depth (yaml-cpp itself keeps both pairs and a lookup finds the first).

#include "ampc/common/yaml_fields_internal.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

// The InputError LoadText gives for `text` (file "f.yaml"); fails when there is none.
InputError Refusal(const std::string& text) {
  try {
    yaml::LoadText(text, "f.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "f.yaml");
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return InputError("", "", "");
}

TEST(YamlFieldsTest, YamlCppItselfKeepsBothPairsOfADuplicateKey) {
  // Why the check exists: the node holds two pairs, and `node["a"]` finds the first.
  const YAML::Node node = YAML::Load("a: 1\na: x\n");
  EXPECT_EQ(node.size(), 2u);
  EXPECT_EQ(node["a"].as<std::string>(), "1");
}

TEST(YamlFieldsTest, DuplicateKeysRefusedAtAnyDepthNamingTheField) {
  InputError e = Refusal("a: 1\nb: 2\na: x\n");
  EXPECT_EQ(e.field(), "a");
  EXPECT_NE(e.problem().find("key given twice (lines 1 and 3)"), std::string::npos)
      << e.what();

  e = Refusal("scenario:\n  duration: 1\n  plant: {m: 1, m: 2}\n");
  EXPECT_EQ(e.field(), "scenario.plant.m");

  e = Refusal("controllers:\n  - name: a\n  - name: b\n    name: c\n");
  EXPECT_EQ(e.field(), "controllers[1].name");

  e = Refusal("grid:\n  scenario.duration: [1, 2]\n  scenario.duration: [3]\n");
  EXPECT_EQ(e.field(), "grid.scenario.duration");
}

TEST(YamlFieldsTest, SameKeyInDifferentMappingsAndAliasesAccepted) {
  const YAML::Node n = yaml::LoadText(
      "a: {x: 1}\nb: {x: 2}\nc: [{x: 1}, {x: 2}]\nd: &d {x: 3}\ne: *d\nf: *d\n",
      "f.yaml");
  EXPECT_EQ(n["b"]["x"].as<int>(), 2);
  EXPECT_EQ(n["f"]["x"].as<int>(), 3);
  EXPECT_TRUE(yaml::LoadText("", "f.yaml").IsNull());
  EXPECT_EQ(yaml::LoadText("---\na: 1\n...\n", "f.yaml")["a"].as<int>(), 1);
}

TEST(YamlFieldsTest, SecondDocumentRefused) {
  InputError e = Refusal("a: 1\n---\nb: 2\n");
  EXPECT_EQ(e.field(), "");
  EXPECT_NE(e.problem().find("second YAML document (line 2)"), std::string::npos)
      << e.what();
  Refusal("a: 1\n---\n");
  Refusal("--- {a: 1}\n--- {a: 2}\n");
}

TEST(YamlFieldsTest, LoadFileChecksTheSame) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("ampc-yaml-fields-" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "a:\n  b: 1\n  b: 2\n";
  try {
    yaml::LoadFile(path.string());
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.field(), "a.b");
  }
  std::ofstream(path) << "a: 1\n--- \nb: 2\n";
  EXPECT_THROW(yaml::LoadFile(path.string()), InputError);
  std::ofstream(path) << "a: 1\nb: 2\n";
  EXPECT_EQ(yaml::LoadFile(path.string())["b"].as<int>(), 2);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ampc
