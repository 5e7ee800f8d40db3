#!/usr/bin/env bash
# Builds the wire decoder's libFuzzer target (tests/fuzz/wire_decode_fuzz.cpp)
# with clang-14, ASan and UBSan, and runs it from the seed corpus for a
# bounded number of executions. Non-interactive; exits non-zero on a build
# failure, a crash, a sanitizer report, a leak or a timeout.
#
#   scripts/fuzz.sh [RUNS]          RUNS: executions, default 1000000
#
# Environment: FUZZ_MAX_SECONDS bounds the wall time (default 1800);
# FUZZ_OUT is the work folder (default build-fuzz). New inputs and crash
# artifacts go there, never into tests/fuzz/corpus.
set -euo pipefail
cd "$(dirname "$0")/.."

runs="${1:-1000000}"
max_seconds="${FUZZ_MAX_SECONDS:-1800}"
out="${FUZZ_OUT:-build-fuzz}"
cxx=clang++-14
if ! command -v "$cxx" >/dev/null; then
  echo "fuzz: $cxx not found (Debian packages clang-14 and libclang-rt-14-dev)" >&2
  exit 2
fi
case "$runs" in
  ''|*[!0-9]*) echo "fuzz: RUNS must be a whole number, got '$runs'" >&2; exit 2 ;;
esac

mkdir -p "$out/corpus/wire_decode" "$out/artifacts"
"$cxx" -std=c++20 -O1 -g -fno-omit-frame-pointer \
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror \
  -I. tests/fuzz/wire_decode_fuzz.cpp src/wire_protocol.cpp src/board_state.cpp \
  -o "$out/wire_decode_fuzz"

cp tests/fuzz/corpus/wire_decode/* "$out/corpus/wire_decode/"
log="$out/wire_decode_fuzz.log"
status=0
"$out/wire_decode_fuzz" -runs="$runs" -max_total_time="$max_seconds" -max_len=256 -timeout=10 \
  -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$out/artifacts/" \
  "$out/corpus/wire_decode" >"$log" 2>&1 || status=$?
tail -n 20 "$log"
executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
if [ "$status" -ne 0 ]; then
  echo "fuzz: FAILED (exit $status) after ${executed:-?} executions; see $log and $out/artifacts/" >&2
  exit 1
fi
if [ -z "$executed" ] || [ "$executed" -lt "$runs" ]; then
  echo "fuzz: FAILED: ${executed:-no} executions of $runs within ${max_seconds} s" >&2
  exit 1
fi
echo "fuzz: wire_decode: $executed executions, 0 crashes"
