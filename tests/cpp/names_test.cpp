// The name tables of names.hpp: every row parses to its value and back, the names are unique and
// lower case, an unknown name throws InputError naming the argument and listing every name.
#include "orientkit/names.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace {

using namespace orientkit;

template <class T, std::size_t N, class Parse>
void check_table(const std::array<Named<T>, N>& table, Parse parse, const char* argument) {
  std::set<std::string> names;
  for (const Named<T>& row : table) {
    SCOPED_TRACE(row.name);
    EXPECT_TRUE(names.insert(row.name).second) << "duplicate name";
    for (const char* c = row.name; *c; ++c) EXPECT_FALSE(*c >= 'A' && *c <= 'Z');
    EXPECT_GT(std::string(row.description).size(), 10u);
    EXPECT_TRUE(parse(row.name) == row.value);
    EXPECT_STREQ(name_of(row.value), row.name);
  }
  for (const char* bad : {"", "SLERP", "Quaternion", "xyz ", "nope"}) {
    if (names.count(bad)) continue;
    SCOPED_TRACE(bad);
    try {
      parse(bad);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.argument(), argument);
      EXPECT_FALSE(e.has_index());
      const std::string what = e.what();
      EXPECT_NE(what.find("'" + std::string(bad) + "'"), std::string::npos) << what;
      for (const std::string& name : names) EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  }
}

TEST(Names, Representations) {
  ASSERT_EQ(kRepresentations.size(), 4u);
  check_table(
      kRepresentations, [](const char* s) { return parse_representation(s); }, "representation");
  try {
    parse_representation("q", "source");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.argument(), "source");
    EXPECT_STREQ(
        e.what(),
        "invalid representation 'q' (one of 'quaternion', 'axis_angle', 'fixed', 'euler')");
  }
}

TEST(Names, BakeMethodsInOrder) {
  const char* order[] = {"slerp", "squad", "nlerp", "euler", "axis_angle", "expmap"};
  ASSERT_EQ(kBakeMethods.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_STREQ(kBakeMethods[i].name, order[i]);
  check_table(
      kBakeMethods, [](const char* s) { return parse_bake_method(s); }, "method");
}

TEST(Names, InterpolationMethodsAreTheQuaternionBakeMethods) {
  ASSERT_EQ(kInterpolationMethods.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_STREQ(kInterpolationMethods[i].name, kBakeMethods[i].name);
  }
  check_table(
      kInterpolationMethods, [](const char* s) { return parse_interpolation_method(s); }, "method");
}

TEST(Names, OrthoMethodsAndAngleKinds) {
  check_table(
      kOrthoMethods, [](const char* s) { return parse_ortho_method(s); }, "method");
  check_table(
      kAngleKinds, [](const char* s) { return parse_angle_kind(s, "kind"); }, "kind");
}

TEST(Names, AxisOrdersAreTheTwelveWithNoAxisRepeatedNextToItself) {
  std::set<std::string> valid;
  for (char a : {'x', 'y', 'z'})
    for (char b : {'x', 'y', 'z'})
      for (char c : {'x', 'y', 'z'})
        if (a != b && b != c) valid.insert({a, b, c});
  ASSERT_EQ(valid.size(), 12u);
  std::set<std::string> listed;
  for (const auto& row : kAxisOrders) {
    listed.insert(row.name);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(row.value.axis[i], row.name[i] - 'x') << row.name;
  }
  EXPECT_EQ(listed, valid);
  check_table(
      kAxisOrders, [](const char* s) { return parse_axis_order(s, "order"); }, "order");
  try {
    parse_axis_order("xxz", "source_order");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.argument(), "source_order");
    EXPECT_STREQ(e.what(),
                 "invalid order 'xxz' (one of xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz, "
                 "lower case)");
  }
}

TEST(Names, InputErrorCarriesArgumentIndexAndFunction) {
  InputError with("key_values", 7, "non-finite value");
  EXPECT_EQ(with.argument(), "key_values");
  EXPECT_TRUE(with.has_index());
  EXPECT_EQ(with.index(), 7u);
  EXPECT_EQ(with.function(), "");
  with.set_function("bake_rotation");
  EXPECT_EQ(with.function(), "bake_rotation");
  const InputError without("method", "invalid method");
  EXPECT_FALSE(without.has_index());
  EXPECT_EQ(without.index(), 0u);
  EXPECT_STREQ(without.what(), "invalid method");
}

}  // namespace
