#pragma once
// The testbench program's exit statuses, and which one an exception that
// ends a command gets. Bad input is what the user can put right: a scenario
// or parameter file, an option, a run folder that cannot be written, a run
// folder to render that is malformed, a tool the run needs that is missing
// (the figures' python3 with matplotlib, the video's OSMesa, font or codec).
// Anything else is an internal error: the program is wrong, not the input.

#include <exception>
#include <string>

namespace nmpc {

inline constexpr int kExitPass = 0;           // every expectation holds
inline constexpr int kExitFail = 1;           // an expectation fails
inline constexpr int kExitBadInput = 2;       // InputError, RenderError, ToolError
inline constexpr int kExitInternalError = 3;  // any other exception

struct ErrorReport {
  int status = kExitInternalError;
  std::string message;  // one or more lines, without the final newline
};

// `error` must hold an exception.
ErrorReport ReportError(const std::exception_ptr& error);

}  // namespace nmpc
