#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ with clang-14, ASan and UBSan,
# and runs each from its seed corpus (tests/fuzz/corpus/TARGET) until it has
# made RUNS executions or run for FUZZ_MAX_SECONDS, whichever comes first.
# Non-interactive; exits non-zero on a build failure, a crash, a sanitizer
# report, a leak or a hang (an input that takes over 10 s).
#
#   scripts/fuzz.sh [RUNS] [TARGET ...]
#
# RUNS: executions per target, default 100000. TARGET: any of
#   wire_decode   the board protocol's decoder and the board behind it
#   parameters    the parameter-file loader (docs/parameters.md)
#   scenario      the scenario loader (scenarios/README.md)
#   set_override  --set KEY.PATH=VALUE overrides on a shipped scenario
#   run_folder    the run-folder reader behind `testbench render`
# (default: all of them). Longer by hand, e.g. an hour on the scenario loader:
#   FUZZ_MAX_SECONDS=3600 scripts/fuzz.sh 1000000000 scenario
#
# Environment: FUZZ_MAX_SECONDS bounds each target's wall time (default 60);
# FUZZ_OUT is the work folder (default build-fuzz). New inputs and crash
# artifacts go there, never into tests/fuzz/corpus. Each target's last line
# is "fuzz: TARGET: N executions in S s, 0 crashes".
set -euo pipefail
cd "$(dirname "$0")/.."

runs="${1:-100000}"
[ "$#" -gt 0 ] && shift
targets=("$@")
[ "${#targets[@]}" -eq 0 ] && targets=(wire_decode parameters scenario set_override run_folder)
max_seconds="${FUZZ_MAX_SECONDS:-60}"
out="${FUZZ_OUT:-build-fuzz}"
cxx=clang++-14
if ! command -v "$cxx" >/dev/null; then
  echo "fuzz: $cxx not found (Debian packages clang-14 and libclang-rt-14-dev)" >&2
  exit 2
fi
case "$runs" in
  ''|*[!0-9]*) echo "fuzz: RUNS must be a whole number, got '$runs'" >&2; exit 2 ;;
esac
case "$max_seconds" in
  ''|*[!0-9]*) echo "fuzz: FUZZ_MAX_SECONDS must be a whole number, got '$max_seconds'" >&2; exit 2 ;;
esac

# Each target's sources besides its own tests/fuzz/TARGET_fuzz.cpp, its
# libraries and its longest input.
plant_model="plant/contract.cpp plant/input_error.cpp plant/yaml_reader.cpp plant/parameter_keys.cpp plant/physical_parameters.cpp plant/lumped_constants.cpp"
scenario_sources="src/scenario.cpp src/sim_link.cpp src/plausibility.cpp controller/nmpc_config.cpp $plant_model"
sources() {
  case "$1" in
    wire_decode) echo "src/wire_protocol.cpp src/board_state.cpp plant/contract.cpp" ;;
    parameters) echo "$plant_model" ;;
    scenario|set_override) echo "$scenario_sources" ;;
    run_folder) echo "render/run_recording.cpp" ;;
    *) return 1 ;;
  esac
}
libraries() {
  case "$1" in
    wire_decode) echo "-lfmt" ;;
    *) echo "-lyaml-cpp -lfmt" ;;
  esac
}
max_len() {
  case "$1" in
    wire_decode) echo 256 ;;
    set_override) echo 1024 ;;
    run_folder) echo 16384 ;;
    *) echo 8192 ;;
  esac
}
for t in "${targets[@]}"; do
  if ! sources "$t" >/dev/null; then
    echo "fuzz: unknown target '$t' (wire_decode parameters scenario set_override run_folder)" >&2
    exit 2
  fi
done

mkdir -p "$out/artifacts"
build() {
  local t="$1"
  # shellcheck disable=SC2046
  "$cxx" -std=c++20 -O1 -g -fno-omit-frame-pointer \
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -DNMPC_CONTRACTS_ABORT \
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror \
    -I. -isystem /usr/include/eigen3 "tests/fuzz/${t}_fuzz.cpp" $(sources "$t") $(libraries "$t") \
    -o "$out/${t}_fuzz" >"$out/${t}_build.log" 2>&1 || { cat "$out/${t}_build.log" >&2; return 1; }
}
# Two builds at a time (the machine has two cores).
pids=()
for t in "${targets[@]}"; do
  build "$t" &
  pids+=($!)
  if [ "${#pids[@]}" -ge 2 ]; then
    wait "${pids[0]}" || { echo "fuzz: building failed" >&2; exit 1; }
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || { echo "fuzz: building failed" >&2; exit 1; }; done

failed=0
for t in "${targets[@]}"; do
  mkdir -p "$out/corpus/$t"
  cp tests/fuzz/corpus/"$t"/* "$out/corpus/$t/"
  log="$out/${t}_fuzz.log"
  status=0
  start=$(date +%s)
  "$out/${t}_fuzz" -runs="$runs" -max_total_time="$max_seconds" -max_len="$(max_len "$t")" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$out/artifacts/${t}-" \
    "$out/corpus/$t" >"$log" 2>&1 || status=$?
  seconds=$(( $(date +%s) - start ))
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  if [ "$status" -ne 0 ]; then
    tail -n 40 "$log"
    echo "fuzz: $t: FAILED (exit $status) after ${executed:-?} executions; see $log and $out/artifacts/" >&2
    failed=1
    continue
  fi
  echo "fuzz: $t: ${executed:-?} executions in $seconds s, 0 crashes"
done
exit "$failed"
