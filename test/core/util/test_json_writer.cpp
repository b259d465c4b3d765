#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ardrone_nav/core/util/json_writer.h"

using namespace ardrone_nav::core;

TEST(JsonWriter, NestedObjectsAndArrays) {
  JsonWriter j;
  j.beginObject().member("a", 1).key("b").beginArray().value(1.5).value(-2).value(true).endArray();
  j.key("c").beginObject().member("d", "x\"y\\z\n").endObject().member("e", 7u).endObject();
  EXPECT_EQ(j.str(), R"({"a":1,"b":[1.5,-2,true],"c":{"d":"x\"y\\z\n"},"e":7})");
}

TEST(JsonWriter, NumbersRoundTripAndNonFiniteIsNull) {
  JsonWriter j;
  j.beginArray().value(0.1).value(1.0 / 3.0).value(std::numeric_limits<double>::quiet_NaN());
  j.value(-std::numeric_limits<double>::infinity()).value(123456789012345ull).value(-1e-300).endArray();
  EXPECT_EQ(j.str(), "[0.1,0.33333333333333331,null,null,123456789012345,-1e-300]");
  EXPECT_EQ(std::strtod("0.33333333333333331", nullptr), 1.0 / 3.0);
}

TEST(JsonWriter, EscapesControlAndNonAsciiBytes) {
  EXPECT_EQ(jsonEscape(std::string("a\x01\xff", 3)), "a\\u0001\\u00ff");
  float arr[3] = {1.f, 2.f, 3.f};
  JsonWriter j;
  j.beginObject().member("v", arr, 3).endObject();
  EXPECT_EQ(j.str(), R"({"v":[1,2,3]})");
}
