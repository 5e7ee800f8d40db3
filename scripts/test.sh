#!/usr/bin/env bash
# Installs what is missing, runs the wire decoder's fuzzer (clang-14, ASan,
# UBSan) for 10^6 executions, builds (Release) and runs every test with
# ctest, whose summary is the last thing printed.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/fuzz.sh 1000000
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DNMPC_WERROR=ON
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
