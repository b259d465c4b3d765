#include "ardrone_nav/core/plan/command.h"

#include <charconv>
#include <cmath>

namespace ardrone_nav {
namespace core {

std::string SourceLocation::str() const {
  if (line <= 0) return file;  // the whole file (it could not be read)
  std::string s = std::to_string(line) + ":" + std::to_string(column);
  return file.empty() ? s : file + ":" + s;
}

std::string PlanError::str() const { return where.str() + ": " + message; }

const char* commandName(CommandType type) {
  switch (type) {
    case CommandType::AutoInit: return "autoInit";
    case CommandType::AutoTakeover: return "autoTakeover";
    case CommandType::Takeoff: return "takeoff";
    case CommandType::Land: return "land";
    case CommandType::SetReference: return "setReference";
    case CommandType::SetMaxControl: return "setMaxControl";
    case CommandType::SetInitialReachDist: return "setInitialReachDist";
    case CommandType::SetStayWithinDist: return "setStayWithinDist";
    case CommandType::SetStayTime: return "setStayTime";
    case CommandType::Goto: return "goto";
    case CommandType::MoveBy: return "moveBy";
    case CommandType::MoveByRel: return "moveByRel";
    case CommandType::LockScaleFP: return "lockScaleFP";
    case CommandType::ClearCommands: return "clearCommands";
    case CommandType::Start: return "start";
    case CommandType::Stop: return "stop";
    case CommandType::Hover: return "hover";
    case CommandType::Wait: return "wait";
    case CommandType::GotoMap: return "goto(map)";
  }
  return "?";
}

const char* macroName(Macro macro) {
  switch (macro) {
    case Macro::None: return "";
    case Macro::Pose: return "$POSE$";
    case Macro::Reference: return "$REFERENCE$";
  }
  return "";
}

std::string formatNumber(double v) {
  if (v == 0.0) return "0";  // also −0: "-0" would only confuse a reader
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string Command::str() const {
  std::string s = commandName(type);
  if (macro != Macro::None) return s + " " + macroName(macro);
  for (double a : args) s += " " + formatNumber(a);
  return s;
}

}  // namespace core
}  // namespace ardrone_nav
