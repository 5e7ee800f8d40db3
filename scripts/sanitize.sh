#!/usr/bin/env bash
# Builds the tests with AddressSanitizer and UndefinedBehaviorSanitizer
# (Debug: Eigen's own assertions on; -O1 so that the closed-loop and
# scenario tests finish in minutes) in build-asan/, and runs the unit,
# closed_loop, scenario (the fault scenarios included) and property labels
# (building only what they run), the property test over 100 runs instead of
# 1000 (NMPC_FAULT_PROPERTY_RUNS) to keep the step's time. Any sanitizer
# report fails the run.
# Warnings are not errors here: the Release build gates them, and GCC 12 at
# -O1 warns falsely inside libstdc++ (std::regex, maybe-uninitialized).
# Installs nothing: run scripts/install-deps.sh first (scripts/test.sh does).
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DNMPC_WERROR=OFF -DNMPC_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
cmake --build build-asan -j"$(nproc)" --target tests_unit tests_closed_loop tests_scenario tests_property
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export NMPC_FAULT_PROPERTY_RUNS=100
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L 'unit|closed_loop|scenario|property'
