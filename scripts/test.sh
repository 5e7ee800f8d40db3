#!/usr/bin/env bash
# Installs what is missing, then, in order:
#   1. the libFuzzer targets (clang-14, ASan, UBSan; scripts/fuzz.sh): the
#      wire decoder for 10^6 executions, the parameter-file and scenario
#      loaders, --set overrides and the run-folder reader for 10^5
#      executions or 60 s each;
#   2. the Release build and every test with ctest. The hil label
#      (rig-emulator and nmpc-controller in real time over loopback) runs
#      first, while nothing else runs; when one of its tests fails the
#      whole label runs once more (the UDP-vs-virtual comparison reads the
#      UDP runs' folders), and the step fails only if it fails again: one
#      stall of the VM's host (tens of milliseconds, seen with no program
#      of ours running) costs a deadline, and that is the machine, not the
#      code;
#   3. the shipped scenarios (scenarios/ and scenarios/faults/) through
#      `testbench suite`, as a user's CI runs them: build/suite/ gets their
#      run folders and report.html, build/suite/junit.xml the JUnit XML
#      (README, "Scenario suites in CI");
#   4. the unit, closed_loop and scenario labels again under ASan and UBSan
#      (Debug, Eigen's assertions on; scripts/sanitize.sh, build-asan/).
# Every step runs whatever the one before found; the last lines are each
# step's verdict and the total, and the exit status is 0 only when the
# fuzzers, the hil tests, the Release tests, the suite and the sanitizer
# tests all passed.
set -euo pipefail
cd "$(dirname "$0")/.."
started=$(date +%s)
elapsed() { local s=$(( $(date +%s) - $1 )); printf '%d min %02d s' $((s / 60)) $((s % 60)); }

./scripts/install-deps.sh

step=$(date +%s)
fuzz=0
./scripts/fuzz.sh 1000000 wire_decode || fuzz=1
FUZZ_MAX_SECONDS=60 ./scripts/fuzz.sh 100000 parameters scenario set_override run_folder || fuzz=1
fuzz_time=$(elapsed "$step")

step=$(date +%s)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DNMPC_WERROR=ON
cmake --build build -j"$(nproc)"
hil=0
ctest --test-dir build --output-on-failure --no-tests=error -L hil ||
  ctest --test-dir build --output-on-failure --no-tests=error -L hil || hil=1
release=0
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE hil || release=1
release_time=$(elapsed "$step")

step=$(date +%s)
suite=0
./build/src/testbench suite scenarios/ scenarios/faults/ --out build/suite --junit build/suite/junit.xml || suite=1
suite_time=$(elapsed "$step")

step=$(date +%s)
sanitizers=0
./scripts/sanitize.sh || sanitizers=1
sanitizer_time=$(elapsed "$step")

verdict() { if [ "$1" -eq 0 ]; then echo passed; else echo FAILED; fi; }
echo
echo "test.sh: fuzzers (5 targets, ASan+UBSan):              $(verdict $fuzz) ($fuzz_time)"
echo "test.sh: hil label (real time, one retry):              $(verdict $hil)"
echo "test.sh: Release build and tests (ctest -LE hil):       $(verdict $release) ($release_time)"
echo "test.sh: shipped scenarios (testbench suite):           $(verdict $suite) ($suite_time; build/suite/report.html)"
echo "test.sh: ASan+UBSan tests (unit|closed_loop|scenario):  $(verdict $sanitizers) ($sanitizer_time)"
if [ $((fuzz + hil + release + suite + sanitizers)) -eq 0 ]; then
  echo "test.sh: PASS in $(elapsed "$started")"
else
  echo "test.sh: FAIL in $(elapsed "$started")"
  exit 1
fi
