#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "ardrone_nav/core/plan/parser.h"

using namespace ardrone_nav::core;

namespace {

Plan parseOk(const std::string& text, const ParseOptions& options = {}) {
  const PlanResult r = parsePlan(text, options);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : formatErrors(r.error()));
  return r.ok() ? r.value() : Plan{};
}

std::vector<PlanError> parseBad(const std::string& text, const ParseOptions& options = {}) {
  const PlanResult r = parsePlan(text, options);
  EXPECT_FALSE(r.ok()) << "accepted: " << text;
  return r.ok() ? std::vector<PlanError>{} : r.error();
}

/// The one error of a one-error plan, as "line:column: message".
std::string oneError(const std::string& text) {
  const auto errors = parseBad(text);
  EXPECT_EQ(errors.size(), 1u) << formatErrors(errors);
  return errors.empty() ? "" : errors[0].str();
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// An in-memory file system for include tests.
ParseOptions memoryFiles(const std::map<std::string, std::string>& files) {
  ParseOptions o;
  o.read_file = [files](const std::string& path, std::string* text, std::string* error) {
    const auto it = files.find(path);
    if (it == files.end()) {
      *error = "No such file or directory";
      return false;
    }
    *text = it->second;
    return true;
  };
  return o;
}

}  // namespace

// ---- every command form ------------------------------------------------------------------------------------

TEST(Parser, EveryTumCommand) {
  const Plan p = parseOk(
      "autoInit 500 800 4000 0.5\n"
      "autoTakeover 400 700 3000 0.3\n"
      "takeoff\n"
      "land\n"
      "setReference 1 2 3 4\n"
      "setMaxControl 0.5\n"
      "setInitialReachDist 0.15\n"
      "setStayWithinDist 0.3\n"
      "setStayTime 2.5\n"
      "goto 1 -2 3.5 -90\n"
      "moveBy 0.1 0.2 0.3 4\n"
      "moveByRel -1 -2 -3 -4\n"
      "lockScaleFP\n"
      "clearCommands\n"
      "start\n"
      "stop\n");
  ASSERT_EQ(p.commands.size(), 16u);
  const CommandType expected[] = {
      CommandType::AutoInit,       CommandType::AutoTakeover,        CommandType::Takeoff,
      CommandType::Land,           CommandType::SetReference,        CommandType::SetMaxControl,
      CommandType::SetInitialReachDist, CommandType::SetStayWithinDist, CommandType::SetStayTime,
      CommandType::Goto,           CommandType::MoveBy,              CommandType::MoveByRel,
      CommandType::LockScaleFP,    CommandType::ClearCommands,       CommandType::Start,
      CommandType::Stop};
  for (std::size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(p.commands[i].type, expected[i]) << i;
    EXPECT_EQ(p.commands[i].where.line, static_cast<int>(i) + 1);
    EXPECT_EQ(p.commands[i].where.column, 1);
  }
  EXPECT_EQ(p.commands[0].args, (std::vector<double>{500, 800, 4000, 0.5}));
  EXPECT_EQ(p.commands[4].args, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(p.commands[9].args, (std::vector<double>{1, -2, 3.5, -90}));
  EXPECT_EQ(p.commands[5].args, (std::vector<double>{0.5}));
  EXPECT_TRUE(p.commands[2].args.empty());
}

TEST(Parser, Extensions) {
  const Plan p = parseOk("hover 3\nwait 0.5\n");
  ASSERT_EQ(p.commands.size(), 2u);
  EXPECT_EQ(p.commands[0].type, CommandType::Hover);
  EXPECT_EQ(p.commands[0].args, (std::vector<double>{3}));
  EXPECT_EQ(p.commands[1].type, CommandType::Wait);
  EXPECT_EQ(p.commands[1].args, (std::vector<double>{0.5}));
}

TEST(Parser, AutoInitTrailingArgumentsTakeDefaults) {
  // Defect 1: "autoInit 500 800" was silently skipped by tum_ardrone.
  const Plan p = parseOk("autoInit\nautoInit 600\nautoInit 500 800\nautoInit 1 2 3\nautoTakeover 500 800\n");
  ASSERT_EQ(p.commands.size(), 5u);
  EXPECT_EQ(p.commands[0].args, (std::vector<double>{500, 800, 4000, 0.5}));
  EXPECT_EQ(p.commands[1].args, (std::vector<double>{600, 800, 4000, 0.5}));
  EXPECT_EQ(p.commands[2].args, (std::vector<double>{500, 800, 4000, 0.5}));
  EXPECT_EQ(p.commands[3].args, (std::vector<double>{1, 2, 3, 0.5}));
  EXPECT_EQ(p.commands[4].args, (std::vector<double>{500, 800, 4000, 0.5}));
  EXPECT_EQ(p.commands[2].str(), "autoInit 500 800 4000 0.5");
}

TEST(Parser, NumberForms) {
  const Plan p = parseOk("goto +1 -2.5 .5 1e1\ngoto 1. -0 3E-1 -1.5e+2\n");
  EXPECT_EQ(p.commands[0].args, (std::vector<double>{1, -2.5, 0.5, 10}));
  EXPECT_EQ(p.commands[1].args, (std::vector<double>{1, 0, 0.3, -150}));
}

TEST(Parser, Macros) {
  const Plan p = parseOk("setReference $POSE$\ngoto $REFERENCE$\nmoveBy $POSE$\nmoveByRel $REFERENCE$\n");
  ASSERT_EQ(p.commands.size(), 4u);
  EXPECT_EQ(p.commands[0].macro, Macro::Pose);
  EXPECT_EQ(p.commands[1].macro, Macro::Reference);
  EXPECT_EQ(p.commands[0].str(), "setReference $POSE$");
  EXPECT_TRUE(p.commands[0].args.empty());
}

TEST(Parser, NormalisedForm) {
  const Plan p = parseOk("   goto\t1.50   -0  2e0   +90   # a comment\n");
  EXPECT_EQ(p.commands[0].str(), "goto 1.5 0 2 90");
  EXPECT_EQ(p.commands[0].where.column, 4);
}

// ---- comments, blank lines, line endings (defect 3) ---------------------------------------------------------

TEST(Parser, CommentsBlankLinesAndLineEndings) {
  const std::string lf = "# header\n\ntakeoff   # up\n   \n\t\ngoto 1 2 3 4#no space needed\n# end\n";
  const std::string crlf = "# header\r\n\r\ntakeoff   # up\r\n   \r\n\t\r\ngoto 1 2 3 4#no space needed\r\n# end\r\n";
  const std::string cr = "# header\r\rtakeoff   # up\r   \r\t\rgoto 1 2 3 4#no space needed\r# end";
  for (const std::string& text : {lf, crlf, cr}) {
    const Plan p = parseOk(text);
    ASSERT_EQ(p.commands.size(), 2u);
    EXPECT_EQ(p.commands[0].type, CommandType::Takeoff);
    EXPECT_EQ(p.commands[0].where.line, 3);
    EXPECT_EQ(p.commands[1].type, CommandType::Goto);
    EXPECT_EQ(p.commands[1].where.line, 6);
    EXPECT_EQ(p.commands[1].args, (std::vector<double>{1, 2, 3, 4}));
  }
  EXPECT_TRUE(parseOk("").commands.empty());
  EXPECT_TRUE(parseOk("\n\n# only comments\n").commands.empty());
  EXPECT_EQ(parseOk("land").commands.size(), 1u);  // no final newline
}

TEST(Parser, ErrorLinesCountCrlfAsOneLine) {
  EXPECT_EQ(oneError("takeoff\r\n\r\nfly 1\r\n"), "3:1: unknown command 'fly'");
}

// ---- errors (defects 2 and 6) -------------------------------------------------------------------------------

TEST(Parser, UnknownCommands) {
  EXPECT_EQ(oneError("gotoX 1 2 3 4"), "1:1: unknown command 'gotoX' (did you mean 'goto'?)");
  EXPECT_EQ(oneError("  Takeoff"), "1:3: unknown command 'Takeoff' (did you mean 'takeoff'?)");
  EXPECT_EQ(oneError("fly"), "1:1: unknown command 'fly'");
  EXPECT_EQ(oneError("setmaxcontrol 1"), "1:1: unknown command 'setmaxcontrol' (did you mean 'setMaxControl'?)");
}

TEST(Parser, ExtraArguments) {
  EXPECT_EQ(oneError("goto 1 2 3 4 junk"),
            "1:14: goto takes 4 arguments (x y z yaw): unexpected 'junk'");
  EXPECT_EQ(oneError("goto 1 2 3 4 5"), "1:14: goto takes 4 arguments (x y z yaw): unexpected '5'");
  EXPECT_EQ(oneError("takeoff now"), "1:9: takeoff takes no arguments: unexpected 'now'");
  EXPECT_EQ(oneError("autoInit 1 2 3 0.5 9"),
            "1:20: autoInit takes at most 4 arguments (moveMs waitMs riseMs speed): unexpected '9'");
  EXPECT_EQ(oneError("setStayTime 1 2"), "1:15: setStayTime takes 1 argument (s): unexpected '2'");
  EXPECT_EQ(oneError("hover 1 2"), "1:9: hover takes 1 argument (seconds): unexpected '2'");
}

TEST(Parser, MissingArguments) {
  EXPECT_EQ(oneError("goto 1 2 3"),
            "1:11: goto needs 4 arguments (x y z yaw), got 3: missing yaw (or give one macro: $POSE$, $REFERENCE$)");
  EXPECT_EQ(oneError("setReference"),
            "1:13: setReference needs 4 arguments (x y z yaw), got 0: missing x y z yaw (or give one macro: $POSE$, "
            "$REFERENCE$)");
  EXPECT_EQ(oneError("setMaxControl   # how much?"), "1:14: setMaxControl needs 1 argument (f), got 0: missing f");
  EXPECT_EQ(oneError("wait"), "1:5: wait needs 1 argument (seconds), got 0: missing seconds");
}

TEST(Parser, StrictNumbers) {
  EXPECT_EQ(oneError("goto 1 2 3 4x"), "1:12: goto: yaw '4x' is not a number");
  EXPECT_EQ(oneError("goto 0x10 2 3 4"), "1:6: goto: x '0x10' is not a number");
  EXPECT_EQ(oneError("goto 1,5 2 3 4"), "1:6: goto: x '1,5' is not a number");
  EXPECT_EQ(oneError("goto inf 2 3 4"), "1:6: goto: x 'inf' is not a number");
  EXPECT_EQ(oneError("goto nan 2 3 4"), "1:6: goto: x 'nan' is not a number");
  EXPECT_EQ(oneError("goto 1e999 2 3 4"), "1:6: goto: x '1e999' is out of range");
  EXPECT_EQ(oneError("goto 1.2.3 2 3 4"), "1:6: goto: x '1.2.3' is not a number");
  EXPECT_EQ(oneError("goto 1e 2 3 4"), "1:6: goto: x '1e' is not a number");
  EXPECT_EQ(oneError("goto - 2 3 4"), "1:6: goto: x '-' is not a number");
  EXPECT_EQ(oneError("setStayTime 2s"), "1:13: setStayTime: s '2s' is not a number");
}

TEST(Parser, Ranges) {
  EXPECT_EQ(oneError("setMaxControl 1.5"), "1:15: setMaxControl: f 1.5 is outside [0, 1]");
  EXPECT_EQ(oneError("setMaxControl -0.1"), "1:15: setMaxControl: f -0.1 is outside [0, 1]");
  EXPECT_EQ(oneError("setInitialReachDist 0"), "1:21: setInitialReachDist: d 0 is outside (0, inf]");
  EXPECT_EQ(oneError("setStayWithinDist -1"), "1:19: setStayWithinDist: d -1 is outside (0, inf]");
  EXPECT_EQ(oneError("setStayTime -1"), "1:13: setStayTime: s -1 is outside [0, 3600]");
  EXPECT_EQ(oneError("hover -2"), "1:7: hover: seconds -2 is outside [0, 3600]");
  EXPECT_EQ(oneError("autoInit 500 800 4000 0"), "1:23: autoInit: speed 0 is outside (0, 1]");
  EXPECT_EQ(oneError("autoInit -5"), "1:10: autoInit: moveMs -5 is outside [0, 60000]");
  parseOk("setMaxControl 0\nsetMaxControl 1\nsetStayTime 0\nhover 0\nautoInit 0 0 0 1\n");
}

TEST(Parser, MacroErrors) {
  EXPECT_EQ(oneError("goto $POSE$ 1"),
            "1:6: goto: $POSE$ stands for all of x y z yaw and must be the only argument");
  EXPECT_EQ(oneError("goto 1 2 3 $REFERENCE$"),
            "1:12: goto: $REFERENCE$ stands for all of x y z yaw and must be the only argument");
  EXPECT_EQ(oneError("goto $HOME$"), "1:6: unknown macro '$HOME$' (known: $POSE$, $REFERENCE$)");
  EXPECT_EQ(oneError("setMaxControl $POSE$"),
            "1:15: setMaxControl: $POSE$ stands for x y z yaw and may only be used in setReference, goto, moveBy and "
            "moveByRel");
  EXPECT_EQ(oneError("goto $pose$"), "1:6: unknown macro '$pose$' (known: $POSE$, $REFERENCE$)");
}

TEST(Parser, SeveralErrorsAllReportedWithLineAndColumn) {
  const std::string plan =
      "takeoff\n"                   // 1 ok
      "goto 1 2 3\n"                // 2 missing yaw at 2:11
      "# comment\n"                 // 3
      "gotoX 1 2 3 4\n"             // 4 unknown at 4:1
      "  setMaxControl 2\n"         // 5 range at 5:17
      "goto 1 2 3 4 junk\r\n"       // 6 extra at 6:14 (CRLF)
      "land\n"                      // 7 ok
      "goto a 2 b 4\n"              // 8 two bad numbers: 8:6 and 8:10
      "end\n";                      // 9 end without repeat
  const auto errors = parseBad(plan);
  ASSERT_EQ(errors.size(), 7u) << formatErrors(errors);
  EXPECT_EQ(errors[0].str(),
            "2:11: goto needs 4 arguments (x y z yaw), got 3: missing yaw (or give one macro: $POSE$, $REFERENCE$)");
  EXPECT_EQ(errors[1].str(), "4:1: unknown command 'gotoX' (did you mean 'goto'?)");
  EXPECT_EQ(errors[2].str(), "5:17: setMaxControl: f 2 is outside [0, 1]");
  EXPECT_EQ(errors[3].str(), "6:14: goto takes 4 arguments (x y z yaw): unexpected 'junk'");
  EXPECT_EQ(errors[4].str(), "8:6: goto: x 'a' is not a number");
  EXPECT_EQ(errors[5].str(), "8:10: goto: z 'b' is not a number");
  EXPECT_EQ(errors[6].str(), "9:1: 'end' without a 'repeat'");
  // Errors carry the file name when one is given.
  ParseOptions o;
  o.file = "plans/x.plan";
  EXPECT_EQ(parseBad("fly\n", o)[0].str(), "plans/x.plan:1:1: unknown command 'fly'");
}

// ---- repeat / end ------------------------------------------------------------------------------------------

TEST(Parser, RepeatExpandsInOrder) {
  const Plan p = parseOk("takeoff\nrepeat 3\n  goto 1 0 1 0\n  goto 0 0 1 0\nend\nland\n");
  ASSERT_EQ(p.commands.size(), 8u);
  EXPECT_EQ(p.commands[0].type, CommandType::Takeoff);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(p.commands[1 + 2 * i].str(), "goto 1 0 1 0");
    EXPECT_EQ(p.commands[1 + 2 * i].where.line, 3);  // every copy points at where it was written
    EXPECT_EQ(p.commands[2 + 2 * i].str(), "goto 0 0 1 0");
  }
  EXPECT_EQ(p.commands[7].type, CommandType::Land);
}

TEST(Parser, NestedRepeat) {
  const Plan p = parseOk("repeat 2\n hover 1\n repeat 3\n  wait 1\n end\nend\n");
  ASSERT_EQ(p.commands.size(), 8u);
  int waits = 0;
  for (const auto& c : p.commands) waits += c.type == CommandType::Wait;
  EXPECT_EQ(waits, 6);
  EXPECT_EQ(p.commands[0].type, CommandType::Hover);
  EXPECT_EQ(p.commands[4].type, CommandType::Hover);
}

TEST(Parser, RepeatErrors) {
  EXPECT_EQ(oneError("repeat 2\ntakeoff\n"), "1:1: repeat has no matching 'end'");
  EXPECT_EQ(oneError("end"), "1:1: 'end' without a 'repeat'");
  EXPECT_EQ(oneError("repeat\nend"), "1:7: repeat needs a count: repeat N ... end");
  EXPECT_EQ(oneError("repeat 0\nend"), "1:8: repeat: N '0' is not a whole number in [1, 10000]");
  EXPECT_EQ(oneError("repeat 2.5\nend"), "1:8: repeat: N '2.5' is not a whole number in [1, 10000]");
  EXPECT_EQ(oneError("repeat x\nend"), "1:8: repeat: N 'x' is not a whole number in [1, 10000]");
  EXPECT_EQ(oneError("repeat 2 3\nend"), "1:10: repeat takes 1 argument (N): unexpected '3'");
  EXPECT_EQ(oneError("repeat 2\nend now"), "2:5: end takes no arguments: unexpected 'now'");
  // An error inside a block is reported once, at the line where it is written.
  EXPECT_EQ(oneError("repeat 5\n goto 1\nend"),
            "2:8: goto needs 4 arguments (x y z yaw), got 1: missing y z yaw (or give one macro: $POSE$, "
            "$REFERENCE$)");
}

TEST(Parser, RepeatExplosionIsRefused) {
  ParseOptions o;
  o.max_commands = 1000;
  const auto errors = parseBad("repeat 100\n repeat 100\n  hover 1\n end\nend\n", o);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_TRUE(contains(errors[0].str(), "more than 1000 commands")) << errors[0].str();
}

// ---- include -----------------------------------------------------------------------------------------------

TEST(Parser, IncludeRelativeToTheIncludingFile) {
  ParseOptions o = memoryFiles({{"plans/main.plan", "takeoff\ninclude sub/leg.plan\nland\n"},
                                {"plans/sub/leg.plan", "goto 1 0 1 0\ninclude more.plan\n"},
                                {"plans/sub/more.plan", "hover 2\n"}});
  const PlanResult r = parsePlanFile("plans/main.plan", o);
  ASSERT_TRUE(r.ok()) << formatErrors(r.error());
  const auto& c = r.value().commands;
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].type, CommandType::Takeoff);
  EXPECT_EQ(c[1].str(), "goto 1 0 1 0");
  EXPECT_EQ(c[1].where.file, "plans/sub/leg.plan");
  EXPECT_EQ(c[1].where.line, 1);
  EXPECT_EQ(c[2].type, CommandType::Hover);
  EXPECT_EQ(c[2].where.file, "plans/sub/more.plan");
  EXPECT_EQ(c[3].type, CommandType::Land);
  EXPECT_EQ(c[3].where.file, "plans/main.plan");
}

TEST(Parser, IncludeInsideRepeat) {
  ParseOptions o = memoryFiles({{"leg.plan", "goto 1 0 1 0\n"}});
  const Plan p = parseOk("repeat 3\ninclude leg.plan\nend\n", o);
  EXPECT_EQ(p.commands.size(), 3u);
}

TEST(Parser, IncludeErrorsCarryTheIncludedFile) {
  ParseOptions o = memoryFiles({{"a.plan", "takeoff\ninclude b.plan\n"}, {"b.plan", "land\ngoto 1 2\n"}});
  const PlanResult r = parsePlanFile("a.plan", o);
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.error().size(), 1u);
  EXPECT_EQ(r.error()[0].str(),
            "b.plan:2:9: goto needs 4 arguments (x y z yaw), got 2: missing z yaw (or give one macro: $POSE$, "
            "$REFERENCE$)");
}

TEST(Parser, IncludeCyclesAreDetected) {
  ParseOptions o = memoryFiles({{"a.plan", "takeoff\ninclude b.plan\n"}, {"b.plan", "include a.plan\n"}});
  const PlanResult r = parsePlanFile("a.plan", o);
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.error().size(), 1u);
  EXPECT_EQ(r.error()[0].where.file, "b.plan");
  EXPECT_EQ(r.error()[0].where.line, 1);
  EXPECT_EQ(r.error()[0].where.column, 9);
  EXPECT_TRUE(contains(r.error()[0].message, "cycle (a.plan -> b.plan -> a.plan)")) << r.error()[0].str();
  // A file including itself.
  ParseOptions self = memoryFiles({{"s.plan", "include s.plan\n"}});
  const PlanResult r2 = parsePlanFile("s.plan", self);
  ASSERT_FALSE(r2.ok());
  EXPECT_TRUE(contains(r2.error()[0].message, "cycle")) << r2.error()[0].str();
}

TEST(Parser, IncludeTheSameFileTwiceIsNoCycle) {
  ParseOptions o = memoryFiles({{"leg.plan", "hover 1\n"}});
  EXPECT_EQ(parseOk("include leg.plan\ninclude leg.plan\n", o).commands.size(), 2u);
}

TEST(Parser, IncludeMissingFileAndSyntax) {
  ParseOptions o = memoryFiles({});
  auto errors = parseBad("include nowhere.plan\n", o);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].str(), "1:9: include: cannot read 'nowhere.plan': No such file or directory");
  errors = parseBad("include\ninclude a b\n", o);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].str(), "1:8: include needs a file: include FILE");
  EXPECT_EQ(errors[1].str(), "2:11: include takes 1 argument (a file name without blanks): unexpected 'b'");
  o.base_directory = "base";
  errors = parseBad("include x.plan\n", o);
  EXPECT_EQ(errors[0].str(), "1:9: include: cannot read 'base/x.plan': No such file or directory");
}

TEST(Parser, UnreadableTopFile) {
  const PlanResult r = parsePlanFile("/nonexistent/dir/plan.plan");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error()[0].str(), "/nonexistent/dir/plan.plan: cannot read '/nonexistent/dir/plan.plan': No such file "
                                "or directory");
}

TEST(Parser, KeywordsListTheWholeLanguage) {
  const auto& k = languageKeywords();
  for (const char* w : {"autoInit", "autoTakeover", "takeoff", "land", "setReference", "setMaxControl",
                        "setInitialReachDist", "setStayWithinDist", "setStayTime", "goto", "moveBy", "moveByRel",
                        "lockScaleFP", "clearCommands", "start", "stop", "hover", "wait", "repeat", "end",
                        "include"}) {
    EXPECT_NE(std::find(k.begin(), k.end(), w), k.end()) << w;
  }
}
