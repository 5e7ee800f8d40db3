// NMPC_DEMAND's report (FILE:LINE, the condition as written, the detail)
// and its cost when the condition holds (the detail is never formatted).

#include "plant/contract.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

void NeedsPositive(int x) { NMPC_DEMAND(x > 0, "NeedsPositive: x = {}", x); }

TEST(Contract, AViolationNamesItsFileLineConditionAndDetail) {
  EXPECT_CONTRACT_VIOLATION(NeedsPositive(-3),
                            "contract_test\\.cpp:[0-9]+: contract violated: x > 0: NeedsPositive: x = -3");
}

TEST(Contract, AHoldingConditionNeitherThrowsNorFormatsItsDetail) {
  int formatted = 0;
  auto detail = [&] { return ++formatted; };
  NMPC_DEMAND(1 + 1 == 2, "never shown: {}", detail());
  EXPECT_EQ(formatted, 0);
  EXPECT_NO_FATAL_FAILURE(NeedsPositive(1));
}

TEST(Contract, ASizeIsReturnedOnceItFits) {
  EXPECT_EQ(NMPC_DEMAND_SIZE(5, 1, "Workspace: horizon"), 5);
  EXPECT_EQ(NMPC_DEMAND_SIZE(0, 0, "Workspace: rows"), 0);
  EXPECT_CONTRACT_VIOLATION(NMPC_DEMAND_SIZE(0, 1, "Workspace: horizon"),
                            "contract_test\\.cpp:[0-9]+: contract violated: .*Workspace: horizon = 0, must be >= 1");
}

#ifndef NMPC_CONTRACTS_ABORT
// A throwing build's violation is a logic error (the caller's bug), which
// the programs report as an internal error, never as bad user input.
TEST(Contract, ThrowsALogicError) {
  static_assert(!kContractsAbort);
  try {
    NeedsPositive(0);
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_NE(dynamic_cast<const ContractViolation*>(&e), nullptr);
    EXPECT_NE(std::string(e.what()).find("NeedsPositive: x = 0"), std::string::npos);
  }
}
#endif

}  // namespace
}  // namespace nmpc
