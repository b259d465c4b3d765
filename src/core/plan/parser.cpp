#include "ardrone_nav/core/plan/parser.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace ardrone_nav {
namespace core {

namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxRepeat = 10000;

/// How one argument is checked: its name (for messages) and the closed or half-open range it must lie in.
struct ArgSpec {
  const char* name;
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;  // lo itself is not allowed
};

struct CommandSpec {
  const char* name;
  CommandType type;
  std::size_t min_args;
  std::vector<ArgSpec> args;
  std::vector<double> defaults;  // for the trailing optional arguments, from min_args on
};

// Durations of autoInit are milliseconds; more than a minute for a manoeuvre step is a typo.
constexpr double kMaxManoeuvreMs = 60000.0;
// Timed extensions are seconds; an hour is far beyond any battery.
constexpr double kMaxSeconds = 3600.0;

const std::vector<CommandSpec>& commandSpecs() {
  static const std::vector<ArgSpec> init_args = {{"moveMs", 0.0, kMaxManoeuvreMs},
                                                 {"waitMs", 0.0, kMaxManoeuvreMs},
                                                 {"riseMs", 0.0, kMaxManoeuvreMs},
                                                 {"speed", 0.0, 1.0, true}};
  // Missing trailing autoInit/autoTakeover arguments: tum_ardrone's usual values (flight-language.md, defect 1).
  static const std::vector<double> init_defaults = {500.0, 800.0, 4000.0, 0.5};
  static const std::vector<ArgSpec> pose_args = {{"x"}, {"y"}, {"z"}, {"yaw"}};
  static const std::vector<CommandSpec> specs = {
      {"autoInit", CommandType::AutoInit, 0, init_args, init_defaults},
      {"autoTakeover", CommandType::AutoTakeover, 0, init_args, init_defaults},
      {"takeoff", CommandType::Takeoff, 0, {}, {}},
      {"land", CommandType::Land, 0, {}, {}},
      {"setReference", CommandType::SetReference, 4, pose_args, {}},
      {"setMaxControl", CommandType::SetMaxControl, 1, {{"f", 0.0, 1.0}}, {}},
      {"setInitialReachDist", CommandType::SetInitialReachDist, 1, {{"d", 0.0, kInf, true}}, {}},
      {"setStayWithinDist", CommandType::SetStayWithinDist, 1, {{"d", 0.0, kInf, true}}, {}},
      {"setStayTime", CommandType::SetStayTime, 1, {{"s", 0.0, kMaxSeconds}}, {}},
      {"goto", CommandType::Goto, 4, pose_args, {}},
      {"moveBy", CommandType::MoveBy, 4, pose_args, {}},
      {"moveByRel", CommandType::MoveByRel, 4, pose_args, {}},
      {"lockScaleFP", CommandType::LockScaleFP, 0, {}, {}},
      {"clearCommands", CommandType::ClearCommands, 0, {}, {}},
      {"start", CommandType::Start, 0, {}, {}},
      {"stop", CommandType::Stop, 0, {}, {}},
      {"hover", CommandType::Hover, 1, {{"seconds", 0.0, kMaxSeconds}}, {}},
      {"wait", CommandType::Wait, 1, {{"seconds", 0.0, kMaxSeconds}}, {}},
  };
  return specs;
}

const CommandSpec* findSpec(const std::string& name) {
  for (const auto& s : commandSpecs()) {
    if (name == s.name) return &s;
  }
  return nullptr;
}

struct Token {
  std::string text;
  int column;  // 1-based, in bytes
};

/// Splits a line (without its ending) at blanks, dropping the comment.
std::vector<Token> tokenize(const std::string& line, int* end_column) {
  std::vector<Token> tokens;
  std::size_t n = line.find('#');
  if (n == std::string::npos) n = line.size();
  std::size_t i = 0;
  *end_column = 1;
  while (i < n) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (c == ' ' || c == '\t' || c == '\v' || c == '\f') {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < n && line[j] != ' ' && line[j] != '\t' && line[j] != '\v' && line[j] != '\f') ++j;
    tokens.push_back({line.substr(i, j - i), static_cast<int>(i) + 1});
    *end_column = static_cast<int>(j) + 1;
    i = j;
  }
  return tokens;
}

/// Splits text into lines at LF, CRLF or a lone CR.
std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::string cur;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n' || c == '\r') {
      lines.push_back(cur);
      cur.clear();
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) lines.push_back(cur);
  return lines;
}

/// A decimal number, the whole token: [+-] digits [. digits] [e [+-] digits], or [+-] . digits [...].
/// No hex, no inf/nan, no trailing characters: "1.5x", "0x10", "1,5" are not numbers.
bool isDecimal(const std::string& s) {
  std::size_t i = 0;
  const std::size_t n = s.size();
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t int_digits = 0, frac_digits = 0;
  while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++int_digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++frac_digits;
  }
  if (int_digits + frac_digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == n;
}

enum class NumberStatus { Ok, NotANumber, OutOfRange };

NumberStatus parseNumber(const std::string& s, double* out) {
  if (!isDecimal(s)) return NumberStatus::NotANumber;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;  // from_chars takes no '+'
  double v = 0.0;
  const auto r = std::from_chars(b, e, v);  // locale-independent, unlike strtod
  if (r.ec == std::errc::result_out_of_range || !std::isfinite(v)) return NumberStatus::OutOfRange;
  if (r.ec != std::errc() || r.ptr != e) return NumberStatus::NotANumber;
  *out = v;
  return NumberStatus::Ok;
}

Macro macroOf(const std::string& s) {
  if (s == "$POSE$") return Macro::Pose;
  if (s == "$REFERENCE$") return Macro::Reference;
  return Macro::None;
}

bool looksLikeMacro(const std::string& s) { return s.size() >= 2 && s.front() == '$'; }

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string suggestion(const std::string& word) {
  std::string best;
  std::size_t best_d = 3;  // more than two edits away is no longer a typo
  for (const auto& k : languageKeywords()) {
    const std::size_t d = editDistance(word, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

std::string describeRange(const ArgSpec& a) {
  std::string lo = a.lo == -kInf ? "-inf" : formatNumber(a.lo);
  std::string hi = a.hi == kInf ? "inf" : formatNumber(a.hi);
  return std::string(a.lo_open ? "(" : "[") + lo + ", " + hi + "]";
}

std::string argList(const CommandSpec& spec) {
  std::string s;
  for (std::size_t i = 0; i < spec.args.size(); ++i) {
    if (i) s += " ";
    s += spec.args[i].name;
  }
  return s;
}

std::string plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

class Parser {
 public:
  explicit Parser(const ParseOptions& options) : options_(options) {}

  void parseText(const std::string& text, const std::string& file, const std::string& base_directory, int depth,
                 std::vector<Command>& out);
  std::vector<PlanError>& errors() { return errors_; }
  std::vector<std::string>& includeStack() { return include_stack_; }

 private:
  struct Block {
    std::vector<Command> commands;
    long count = 1;
    SourceLocation where;
  };

  void error(const std::string& file, int line, int column, const std::string& message) {
    errors_.push_back({{file, line, column}, message});
  }
  void parseCommand(const CommandSpec& spec, const std::vector<Token>& tokens, int end_column,
                    const SourceLocation& where, std::vector<Command>& out);
  void parseRepeat(const std::vector<Token>& tokens, int end_column, const SourceLocation& where,
                   std::vector<Block>& stack);
  void parseEnd(const std::vector<Token>& tokens, const SourceLocation& where, std::vector<Block>& stack);
  void parseInclude(const std::vector<Token>& tokens, int end_column, const SourceLocation& where,
                    const std::string& base_directory, int depth, std::vector<Command>& out);
  /// Appends `count` copies of `body` to `out` unless that would exceed max_commands.
  bool append(std::vector<Command>& out, const std::vector<Command>& body, long count, const SourceLocation& where);

  const ParseOptions& options_;
  std::vector<PlanError> errors_;
  std::vector<std::string> include_stack_;  // the files being read, outermost first (for cycles)
  bool too_many_reported_ = false;
};

void Parser::parseText(const std::string& text, const std::string& file, const std::string& base_directory,
                       int depth, std::vector<Command>& out) {
  std::vector<Block> stack(1);
  const std::vector<std::string> lines = splitLines(text);
  for (std::size_t n = 0; n < lines.size(); ++n) {
    int end_column = 1;
    const std::vector<Token> tokens = tokenize(lines[n], &end_column);
    if (tokens.empty()) continue;
    const SourceLocation where{file, static_cast<int>(n) + 1, tokens[0].column};
    const std::string& name = tokens[0].text;
    if (name == "repeat") {
      parseRepeat(tokens, end_column, where, stack);
    } else if (name == "end") {
      parseEnd(tokens, where, stack);
    } else if (name == "include") {
      parseInclude(tokens, end_column, where, base_directory, depth, stack.back().commands);
    } else if (const CommandSpec* spec = findSpec(name)) {
      parseCommand(*spec, tokens, end_column, where, stack.back().commands);
    } else {
      std::string msg = "unknown command '" + name + "'";
      const std::string s = suggestion(name);
      if (!s.empty()) msg += " (did you mean '" + s + "'?)";
      error(file, where.line, where.column, msg);
    }
  }
  while (stack.size() > 1) {
    const Block& b = stack.back();
    error(b.where.file, b.where.line, b.where.column, "repeat has no matching 'end'");
    stack.pop_back();
  }
  append(out, stack.front().commands, 1, {file, 0, 0});
}

void Parser::parseCommand(const CommandSpec& spec, const std::vector<Token>& tokens, int end_column,
                          const SourceLocation& where, std::vector<Command>& out) {
  const std::string& file = where.file;
  const int line = where.line;
  const std::size_t given = tokens.size() - 1;
  const std::size_t max_args = spec.args.size();
  const bool pose = isPoseCommand(spec.type);
  Command cmd;
  cmd.type = spec.type;
  cmd.where = where;
  bool ok = true;

  // A macro stands for all four numbers of a pose command, so it must be the only argument.
  std::size_t macros = 0;
  for (std::size_t i = 1; i < tokens.size(); ++i) {
    const Token& t = tokens[i];
    if (!looksLikeMacro(t.text)) continue;
    ++macros;
    const Macro m = macroOf(t.text);
    if (m == Macro::None) {
      error(file, line, t.column, "unknown macro '" + t.text + "' (known: $POSE$, $REFERENCE$)");
      ok = false;
    } else if (!pose) {
      error(file, line, t.column,
            std::string(spec.name) + ": " + t.text +
                " stands for x y z yaw and may only be used in setReference, goto, moveBy and moveByRel");
      ok = false;
    } else if (given != 1) {
      error(file, line, t.column,
            std::string(spec.name) + ": " + t.text + " stands for all of x y z yaw and must be the only argument");
      ok = false;
    } else {
      cmd.macro = m;
    }
  }
  if (macros > 0) {
    if (ok) out.push_back(cmd);
    return;
  }

  if (given > max_args) {
    const Token& extra = tokens[max_args + 1];
    std::string msg = std::string(spec.name) + " takes " +
                      (max_args == 0 ? std::string("no arguments")
                                     : (spec.min_args == max_args ? "" : "at most ") + plural(max_args, "argument") +
                                           " (" + argList(spec) + ")");
    error(file, line, extra.column, msg + ": unexpected '" + extra.text + "'");
    ok = false;
  }
  if (given < spec.min_args) {
    std::string missing;
    for (std::size_t i = given; i < spec.min_args; ++i) missing += (missing.empty() ? "" : " ") + std::string(spec.args[i].name);
    error(file, line, end_column,
          std::string(spec.name) + " needs " + plural(spec.min_args, "argument") + " (" + argList(spec) +
              "), got " + std::to_string(given) + ": missing " + missing +
              (pose ? " (or give one macro: $POSE$, $REFERENCE$)" : ""));
    ok = false;
  }
  for (std::size_t i = 0; i < std::min(given, max_args); ++i) {
    const Token& t = tokens[i + 1];
    const ArgSpec& a = spec.args[i];
    double v = 0.0;
    switch (parseNumber(t.text, &v)) {
      case NumberStatus::NotANumber:
        error(file, line, t.column, std::string(spec.name) + ": " + a.name + " '" + t.text + "' is not a number");
        ok = false;
        continue;
      case NumberStatus::OutOfRange:
        error(file, line, t.column, std::string(spec.name) + ": " + a.name + " '" + t.text + "' is out of range");
        ok = false;
        continue;
      case NumberStatus::Ok:
        break;
    }
    if (v < a.lo || v > a.hi || (a.lo_open && v == a.lo)) {
      error(file, line, t.column,
            std::string(spec.name) + ": " + a.name + " " + t.text + " is outside " + describeRange(a));
      ok = false;
      continue;
    }
    cmd.args.push_back(v);
  }
  if (!ok) return;
  for (std::size_t i = cmd.args.size(); i < max_args; ++i) cmd.args.push_back(spec.defaults.at(i - spec.min_args));
  append(out, {cmd}, 1, where);
}

void Parser::parseRepeat(const std::vector<Token>& tokens, int end_column, const SourceLocation& where,
                         std::vector<Block>& stack) {
  Block b;
  b.where = where;
  if (tokens.size() < 2) {
    error(where.file, where.line, end_column, "repeat needs a count: repeat N ... end");
  } else {
    if (tokens.size() > 2) {
      error(where.file, where.line, tokens[2].column,
            "repeat takes 1 argument (N): unexpected '" + tokens[2].text + "'");
    }
    const Token& t = tokens[1];
    double v = 0.0;
    const NumberStatus st = parseNumber(t.text, &v);
    if (st != NumberStatus::Ok || v != std::floor(v) || v < 1 || v > kMaxRepeat) {
      error(where.file, where.line, t.column,
            "repeat: N '" + t.text + "' is not a whole number in [1, " + std::to_string(kMaxRepeat) + "]");
    } else {
      b.count = static_cast<long>(v);
    }
  }
  stack.push_back(std::move(b));  // even when the count is wrong: its 'end' must still match
}

void Parser::parseEnd(const std::vector<Token>& tokens, const SourceLocation& where, std::vector<Block>& stack) {
  if (tokens.size() > 1) {
    error(where.file, where.line, tokens[1].column, "end takes no arguments: unexpected '" + tokens[1].text + "'");
  }
  if (stack.size() < 2) {
    error(where.file, where.line, where.column, "'end' without a 'repeat'");
    return;
  }
  Block body = std::move(stack.back());
  stack.pop_back();
  append(stack.back().commands, body.commands, body.count, body.where);
}

void Parser::parseInclude(const std::vector<Token>& tokens, int end_column, const SourceLocation& where,
                          const std::string& base_directory, int depth, std::vector<Command>& out) {
  if (tokens.size() < 2) {
    error(where.file, where.line, end_column, "include needs a file: include FILE");
    return;
  }
  if (tokens.size() > 2) {
    error(where.file, where.line, tokens[2].column,
          "include takes 1 argument (a file name without blanks): unexpected '" + tokens[2].text + "'");
    return;
  }
  const Token& t = tokens[1];
  fs::path p(t.text);
  if (p.is_relative() && !base_directory.empty()) p = fs::path(base_directory) / p;
  p = p.lexically_normal();
  const std::string path = p.string();
  std::error_code ec;
  fs::path key_path = fs::weakly_canonical(p, ec);
  const std::string key = ec ? fs::absolute(p, ec).lexically_normal().string() : key_path.string();

  const auto cycle = std::find(include_stack_.begin(), include_stack_.end(), key);
  if (cycle != include_stack_.end()) {
    std::string chain;
    for (auto it = cycle; it != include_stack_.end(); ++it) chain += fs::path(*it).filename().string() + " -> ";
    error(where.file, where.line, t.column,
          "include: '" + t.text + "' is already being read: the includes form a cycle (" + chain +
              p.filename().string() + ")");
    return;
  }
  if (depth + 1 > options_.max_include_depth) {
    error(where.file, where.line, t.column,
          "include: more than " + std::to_string(options_.max_include_depth) + " nested includes");
    return;
  }
  std::string text, why;
  if (!options_.read_file || !options_.read_file(path, &text, &why)) {
    error(where.file, where.line, t.column, "include: cannot read '" + path + "': " + why);
    return;
  }
  include_stack_.push_back(key);
  parseText(text, path, p.parent_path().string(), depth + 1, out);
  include_stack_.pop_back();
}

bool Parser::append(std::vector<Command>& out, const std::vector<Command>& body, long count,
                    const SourceLocation& where) {
  const std::size_t add = body.size() * static_cast<std::size_t>(std::max(0L, count));
  if (out.size() + add > options_.max_commands) {
    if (!too_many_reported_) {
      too_many_reported_ = true;
      errors_.push_back({where, "the plan would have more than " + std::to_string(options_.max_commands) +
                                    " commands once repeat blocks and includes are expanded"});
    }
    return false;
  }
  for (long i = 0; i < count; ++i) out.insert(out.end(), body.begin(), body.end());
  return true;
}

std::string keyOf(const std::string& path) {
  std::error_code ec;
  fs::path k = fs::weakly_canonical(fs::path(path), ec);
  return ec ? fs::absolute(fs::path(path), ec).lexically_normal().string() : k.string();
}

}  // namespace

bool readPlanFileFromDisk(const std::string& path, std::string* text, std::string* error) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    *error = "it is a directory";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = std::strerror(errno);
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    *error = "read error";
    return false;
  }
  *text = ss.str();
  return true;
}

const std::vector<std::string>& languageKeywords() {
  static const std::vector<std::string> words = [] {
    std::vector<std::string> w;
    for (const auto& s : commandSpecs()) w.push_back(s.name);
    w.push_back("repeat");
    w.push_back("end");
    w.push_back("include");
    return w;
  }();
  return words;
}

PlanResult parsePlan(const std::string& text, const ParseOptions& options) {
  Parser parser(options);
  if (!options.file.empty()) parser.includeStack().push_back(keyOf(options.file));
  Plan plan;
  parser.parseText(text, options.file, options.base_directory, 0, plan.commands);
  if (!parser.errors().empty()) return std::move(parser.errors());
  return plan;
}

PlanResult parsePlanFile(const std::string& path, ParseOptions options) {
  options.file = path;
  options.base_directory = fs::path(path).parent_path().string();
  std::string text, why;
  if (!options.read_file || !options.read_file(path, &text, &why)) {
    return std::vector<PlanError>{{{path, 0, 0}, "cannot read '" + path + "': " + why}};
  }
  return parsePlan(text, options);
}

std::string formatErrors(const std::vector<PlanError>& errors) {
  std::string s;
  for (const auto& e : errors) s += (s.empty() ? "" : "\n") + e.str();
  return s;
}

}  // namespace core
}  // namespace ardrone_nav
