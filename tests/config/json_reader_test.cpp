#include "mergemu/config/json_reader.hpp"

#include <gtest/gtest.h>

namespace mergemu::config {
namespace {

using nlohmann::json;

TEST(ObjectReader, RejectsANonObject) {
  EXPECT_THROW(ObjectReader(json::array(), "controller"), ConfigError);
}

TEST(ObjectReader, RejectsUnknownKeysNamingThePath) {
  const json j = {{"alpha", 1.0}, {"bogus", 2}};
  ObjectReader r(j, "section");
  double alpha = 0.0;
  r.Read("alpha", alpha);
  try {
    r.Finish();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "section.bogus");
    EXPECT_EQ(e.value(), "2");
    EXPECT_NE(e.expected().find("alpha"), std::string::npos);
  }
}

TEST(ObjectReader, RejectsWrongTypes) {
  const json j = {{"d", "fast"}, {"i", 2.5}, {"b", 1}, {"s", 3}};
  ObjectReader r(j, "x");
  double d = 0.0;
  int i = 0;
  bool b = false;
  std::string s;
  EXPECT_THROW(r.Read("d", d), ConfigError);
  EXPECT_THROW(r.Read("i", i), ConfigError);
  EXPECT_THROW(r.Read("b", b), ConfigError);
  EXPECT_THROW(r.Read("s", s), ConfigError);
}

TEST(ObjectReader, RejectsIntegersThatDoNotFit) {
  const json j = {{"i", 1LL << 40}};
  ObjectReader r(j, "");
  int i = 0;
  EXPECT_THROW(r.Read("i", i), ConfigError);
}

TEST(ObjectReader, KeepsDefaultsForAbsentKeysAndReadsPresentOnes) {
  const json j = {{"i", 40.0}, {"b", true}};
  ObjectReader r(j, "");
  double d = 1.5;
  int i = 0;
  bool b = false;
  r.Read("d", d);
  r.Read("i", i);
  r.Read("b", b);
  r.Finish();
  EXPECT_EQ(d, 1.5);
  EXPECT_EQ(i, 40);
  EXPECT_TRUE(b);
}

TEST(ThrowIfInvalid, PutsTheStructsFieldUnderThePath) {
  try {
    ThrowIfInvalid(common::FieldError{"min_spacing_m", "-1", "a finite value > 0"}, "controller");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "controller.min_spacing_m");
    EXPECT_EQ(e.value(), "-1");
    EXPECT_EQ(e.expected(), "a finite value > 0");
    EXPECT_STREQ(e.what(), "controller.min_spacing_m = -1: expected a finite value > 0");
  }
  EXPECT_NO_THROW(ThrowIfInvalid(std::nullopt, "controller"));
}

}  // namespace
}  // namespace mergemu::config
