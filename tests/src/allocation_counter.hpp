#pragma once
// A count of every global operator new in the program. Linking
// allocation_counter.cpp replaces the global allocation functions; they
// live in their own translation unit so that no caller sees malloc and free
// behind them.

namespace nmpc::testing {

// Allocations so far, over all threads.
long AllocationCount();

}  // namespace nmpc::testing
