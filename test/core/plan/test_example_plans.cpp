#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "ardrone_nav/core/plan/parser.h"

using namespace ardrone_nav::core;

namespace {

const std::string kPlans = std::string(ARDRONE_NAV_SOURCE_DIR) + "/flightplans";

Plan load(const std::string& name) {
  const PlanResult r = parsePlanFile(kPlans + "/" + name);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : formatErrors(r.error()));
  return r.ok() ? r.value() : Plan{};
}

int count(const Plan& p, CommandType t) {
  int n = 0;
  for (const auto& c : p.commands) n += c.type == t;
  return n;
}

}  // namespace

TEST(ExamplePlans, EveryPlanInTheDirectoryIsValid) {
  int n = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(kPlans)) {
    if (entry.path().extension() != ".plan") continue;
    ++n;
    const PlanResult r = parsePlanFile(entry.path().string());
    EXPECT_TRUE(r.ok()) << entry.path() << ":\n" << (r.ok() ? "" : formatErrors(r.error()));
  }
  EXPECT_GE(n, 5);
}

TEST(ExamplePlans, DefaultSquare) {
  const Plan p = load("square.plan");
  ASSERT_EQ(p.commands.size(), 11u);
  EXPECT_EQ(p.commands.front().type, CommandType::Takeoff);
  EXPECT_EQ(p.commands.back().type, CommandType::Land);
  EXPECT_EQ(count(p, CommandType::Goto), 6);
  // Back to the start: the last goto is the first.
  EXPECT_EQ(p.commands[4].str(), "goto 0 0 1 0");
  EXPECT_EQ(p.commands[9].str(), "goto 0 0 1 0");
}

TEST(ExamplePlans, TumStyleUsesTheTwoNumberAutoInitAndMacros) {
  const Plan p = load("tum_style.plan");
  EXPECT_EQ(p.commands[0].str(), "autoInit 500 800 4000 0.5");
  EXPECT_EQ(p.commands[1].macro, Macro::Pose);
  EXPECT_EQ(count(p, CommandType::LockScaleFP), 1);
}

TEST(ExamplePlans, ExtensionsExpand) {
  const Plan p = load("extensions.plan");
  EXPECT_EQ(p.commands.size(), 19u);
  EXPECT_EQ(count(p, CommandType::Hover), 1);
  EXPECT_EQ(count(p, CommandType::Wait), 2);
  EXPECT_EQ(count(p, CommandType::Goto), 2 + 2 * 4);
  EXPECT_EQ(count(p, CommandType::MoveBy), 1);
  EXPECT_EQ(count(p, CommandType::MoveByRel), 1);
}

TEST(ExamplePlans, FigureTargetsYawAtPlusMinus180) {
  const Plan p = load("figure.plan");
  int at_180 = 0;
  for (const auto& c : p.commands) {
    if (c.type == CommandType::Goto && std::fabs(c.args[3]) == 180.0) ++at_180;
  }
  EXPECT_EQ(at_180, 2);
}
