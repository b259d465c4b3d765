/**
 * @file parser.h
 * @brief The flight language's parser: a whole plan is validated before anything of it is used, and every error
 * is reported (as `line:column: message`), not only the first.
 *
 * The language is tum_ardrone's command set, read strictly (whole tokens, finite numbers, exact arity, with the
 * documented defaults for autoInit/autoTakeover), plus comments (`#` to the end of the line), blank lines, any
 * line ending (LF, CRLF, CR), and the extensions `hover seconds`, `wait seconds`, `repeat N` … `end` and
 * `include FILE`. docs/flight-language.md is the reference.
 */
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "ardrone_nav/core/plan/command.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// Reads a file for `include`: true and the text, or false and why not.
using PlanFileReader = std::function<bool(const std::string& path, std::string* text, std::string* error)>;

/// Reads from the filesystem.
bool readPlanFileFromDisk(const std::string& path, std::string* text, std::string* error);

struct ParseOptions {
  /// The name errors of the top-level text carry ("" for text given directly: errors are "line:column: ...").
  std::string file;
  /// The directory `include` paths of the top-level text are relative to ("": the current directory).
  std::string base_directory;
  int max_include_depth = 16;
  /// The most commands a plan may have after repeat blocks and includes are expanded.
  std::size_t max_commands = 100000;
  PlanFileReader read_file = readPlanFileFromDisk;
};

using PlanResult = Result<Plan, std::vector<PlanError>>;

/// Parses and validates a plan given as text.
PlanResult parsePlan(const std::string& text, const ParseOptions& options = {});

/**
 * @brief Parses and validates a plan file: errors carry its path, and its includes are relative to its directory.
 * `options.file` and `options.base_directory` are set from `path`.
 */
PlanResult parsePlanFile(const std::string& path, ParseOptions options = {});

/// Every error, one per line.
std::string formatErrors(const std::vector<PlanError>& errors);

/// The command names of the language, for completion and "did you mean".
const std::vector<std::string>& languageKeywords();

}  // namespace core
}  // namespace ardrone_nav
