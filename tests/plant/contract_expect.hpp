#pragma once
// EXPECT_CONTRACT_VIOLATION(statement, regex): the statement violates a
// contract (plant/contract.hpp) whose message matches `regex`. A build that
// throws must throw ContractViolation; a build that aborts on violations
// (NMPC_CONTRACTS_ABORT: Debug, the sanitizers) must die with the message on
// stderr. Either way a statement that violates nothing fails the test.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "plant/contract.hpp"

#ifdef NMPC_CONTRACTS_ABORT
#define EXPECT_CONTRACT_VIOLATION(statement, regex) EXPECT_DEATH(statement, regex)
#else
#define EXPECT_CONTRACT_VIOLATION(statement, regex)                  \
  EXPECT_THAT([&] { statement; },                                    \
              ::testing::ThrowsMessage<::nmpc::ContractViolation>( \
                  ::testing::ContainsRegex(regex)))
#endif
