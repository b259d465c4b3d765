/**
 * @file command.h
 * @brief The commands of the flight language (docs/flight-language.md) as parsed: type, numbers, macro, and where
 * in which file they were written.
 */
#pragma once

#include <array>
#include <string>
#include <vector>

#include "ardrone_nav/core/control/types.h"

namespace ardrone_nav {
namespace core {

/// Where a command or an error was written: file ("" for text given directly), line and column, 1-based.
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;

  /// "line:column" or "file:line:column".
  std::string str() const;
};

enum class CommandType {
  // tum_ardrone's command set
  AutoInit,             ///< autoInit [moveMs [waitMs [riseMs [speed]]]]
  AutoTakeover,         ///< autoTakeover [moveMs [waitMs [riseMs [speed]]]]
  Takeoff,              ///< takeoff
  Land,                 ///< land
  SetReference,         ///< setReference x y z yaw | setReference MACRO
  SetMaxControl,        ///< setMaxControl f
  SetInitialReachDist,  ///< setInitialReachDist d
  SetStayWithinDist,    ///< setStayWithinDist d
  SetStayTime,          ///< setStayTime s
  Goto,                 ///< goto x y z yaw | goto MACRO
  MoveBy,               ///< moveBy x y z yaw | moveBy MACRO
  MoveByRel,            ///< moveByRel x y z yaw | moveByRel MACRO
  LockScaleFP,          ///< lockScaleFP
  ClearCommands,        ///< clearCommands (immediate)
  Start,                ///< start (immediate)
  Stop,                 ///< stop (immediate)
  // ardrone_nav's extensions (repeat/end and include are expanded by the parser and never appear here)
  Hover,  ///< hover seconds
  Wait,   ///< wait seconds
  // not in the language: autopilot/goto, a target given directly in `map`
  GotoMap,
};

/// The name as written in a plan ("autoInit", "goto", ...); "goto(map)" for GotoMap.
const char* commandName(CommandType type);

/// A macro standing for the four numbers of a pose command, replaced when the command is taken from the queue.
enum class Macro {
  None,
  Pose,       ///< $POSE$: x y z yaw of the current estimate (plan frame)
  Reference,  ///< $REFERENCE$: the current reference (plan frame)
};

/// "$POSE$", "$REFERENCE$" ("" for None).
const char* macroName(Macro macro);

/// clearCommands, start and stop act when they are given, never through the queue.
inline bool isImmediate(CommandType t) {
  return t == CommandType::ClearCommands || t == CommandType::Start || t == CommandType::Stop;
}
/// The commands that take x y z yaw (or a macro).
inline bool isPoseCommand(CommandType t) {
  return t == CommandType::SetReference || t == CommandType::Goto || t == CommandType::MoveBy ||
         t == CommandType::MoveByRel || t == CommandType::GotoMap;
}
/// The commands that drive the visual tracker's map initialisation.
inline bool needsTracker(CommandType t) { return t == CommandType::AutoInit || t == CommandType::AutoTakeover; }

/**
 * @brief One parsed command.
 *
 * `args` holds the numbers with the defaults filled in (autoInit 500 800 → 500 800 4000 0.5), in the units
 * written (plan frame, degrees, milliseconds); for GotoMap it holds x y z yaw in `map` (m, rad). A pose command
 * with a macro has `macro` set and its numbers are filled in when it is executed.
 */
struct Command {
  CommandType type = CommandType::Takeoff;
  std::vector<double> args;
  Macro macro = Macro::None;
  SourceLocation where;

  /// The command normalised: canonical name, every argument (defaults included), shortest round-trip numbers.
  std::string str() const;
};

/// A whole validated plan, repeat blocks and includes expanded, in execution order.
struct Plan {
  std::vector<Command> commands;
};

/// An error of a plan: where, and what is wrong in words.
struct PlanError {
  SourceLocation where;
  std::string message;

  /// "line:column: message" (or "file:line:column: message" inside an included file).
  std::string str() const;
};

/// Shortest decimal text that reads back as the same double ("1", "-0.5", "0.1").
std::string formatNumber(double v);

}  // namespace core
}  // namespace ardrone_nav
