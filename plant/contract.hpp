#pragma once
// Contracts at public entry points, in the spirit of Drake's DRAKE_DEMAND and
// DRAKE_THROW_UNLESS. A violated precondition is the caller's bug (a size
// that does not fit, a non-finite setting, dt <= 0), not bad user input:
// user input is validated where it is read and reported as InputError.
//
//   NMPC_DEMAND(condition, "format {}", args...);
//
// checks `condition` in every build. When it does not hold:
// - by default (Release) it throws ContractViolation, whose what() is
//   "FILE:LINE: contract violated: CONDITION: DETAIL", so a
//   program can report it and exit instead of crashing;
// - with NMPC_CONTRACTS_ABORT defined (Debug and sanitizer builds) it prints
//   the same line to stderr and aborts, so that a debugger or the
//   sanitizer's report shows the caller's stack.
// The detail is a fmt format string with its arguments, formatted only on
// failure; it names the entry point. Use it where throwing is allowed:
// constructors, Reset, setup. A constructor whose members are sized by an
// argument checks it in a function called from the first initialiser, so
// that nothing is sized by a bad value.
// The real-time step is noexcept and reports bad per-step input through its
// status or the bounded-command path instead.

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace nmpc {

class ContractViolation : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// Throws ContractViolation, or aborts under NMPC_CONTRACTS_ABORT.
[[noreturn]] void ContractFailed(const char* file, int line, const char* condition, const std::string& detail);

// `size` once size >= at_least holds, else as NMPC_DEMAND fails (at the
// caller's FILE:LINE, NMPC_DEMAND_SIZE): for the member initialisers of a
// workspace, which must check a size before storage is made of it. `what`
// names the entry point and the argument.
int DemandSize(int size, int at_least, const char* what, const char* file, int line);

// Whether this build aborts on a violated contract (NMPC_CONTRACTS_ABORT).
constexpr bool kContractsAbort =
#ifdef NMPC_CONTRACTS_ABORT
    true;
#else
    false;
#endif

}  // namespace nmpc

#define NMPC_DEMAND_SIZE(size, at_least, what) ::nmpc::DemandSize((size), (at_least), (what), __FILE__, __LINE__)

#define NMPC_DEMAND(condition, ...)                                                      \
  do {                                                                                  \
    if (!(condition)) [[unlikely]]                                                      \
      ::nmpc::ContractFailed(__FILE__, __LINE__, #condition, fmt::format(__VA_ARGS__)); \
  } while (false)
