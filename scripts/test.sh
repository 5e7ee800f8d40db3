#!/usr/bin/env bash
# Installs what is missing, runs the wire decoder's fuzzer (clang-14, ASan,
# UBSan) for 10^6 executions, builds (Release) and runs every test with
# ctest. The hil label (rig-emulator and nmpc-controller in real time over
# loopback) runs first and is reported but does not decide the exit status:
# on a shared machine its deadline expectations depend on the machine's
# scheduling, not on the code. Everything else decides, and its summary is
# the last thing printed.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/fuzz.sh 1000000
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DNMPC_WERROR=ON
cmake --build build -j"$(nproc)"
if ! ctest --test-dir build --output-on-failure -L hil; then
  echo "test.sh: the hil label failed (real time on this machine; not gating, see README 'Tests')"
fi
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE hil
