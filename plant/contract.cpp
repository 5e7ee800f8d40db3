#include "plant/contract.hpp"

#include <cstdio>
#include <cstdlib>

namespace nmpc {

void ContractFailed(const char* file, int line, const char* condition, const std::string& detail) {
  const std::string message = fmt::format("{}:{}: contract violated: {}: {}", file, line, condition, detail);
  if constexpr (kContractsAbort) {
    std::fprintf(stderr, "%s\n", message.c_str());
    std::fflush(stderr);
    std::abort();
  } else {
    throw ContractViolation(message);
  }
}

int DemandSize(int size, int at_least, const char* what, const char* file, int line) {
  if (size < at_least) [[unlikely]]
    ContractFailed(file, line, "size >= at_least", fmt::format("{} = {}, must be >= {}", what, size, at_least));
  return size;
}

}  // namespace nmpc
