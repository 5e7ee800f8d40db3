#!/bin/bash
#SBATCH --job-name=testbench-sweep
# A testbench sweep on Slurm: a job array, one shard a task, and a merge job
# that starts when every task has ended (docs/sweep.md, "Slurm").
#
#   SWEEP=scenarios/sweeps/pendulum_mass.yaml OUT=/shared/runs/mass SHARDS=8 \
#       scripts/slurm/sweep.sbatch
#
# Run it (not sbatch it): it submits itself twice, as the array and as the
# merge, and prints "ARRAY_JOB_ID MERGE_JOB_ID". Environment:
#   SWEEP        the sweep file                                  (required)
#   OUT          the merged sweep folder, on a file system every node sees
#                (required); the shards go to OUT.shards/shard_K, the jobs'
#                output to OUT.logs/
#   SHARDS       the number of shards, one array task each       (required)
#   CPUS         cores a task (testbench sweep --jobs)            (default 2)
#   TESTBENCH    the program                   (default build/src/testbench)
#   FIGURES      0: no map.png                                   (default 1)
#   SBATCH_ARGS  more sbatch options for both jobs (a partition, a time limit)
# The program, the sweep's base scenario and its parameter file must be at
# the same paths on every node.
set -euo pipefail

if [ -z "${SWEEP_TASK:-}" ]; then
  : "${SWEEP:?set SWEEP to the sweep file}" "${OUT:?set OUT to the sweep folder}" "${SHARDS:?set SHARDS}"
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
  TESTBENCH=$(realpath "${TESTBENCH:-$root/build/src/testbench}")
  SWEEP=$(realpath "$SWEEP")
  OUT=$(realpath -m "$OUT")
  CPUS=${CPUS:-2}
  FIGURES=${FIGURES:-1}
  [ -x "$TESTBENCH" ] || { echo "sweep.sbatch: $TESTBENCH is not a program" >&2; exit 2; }
  case "$SHARDS" in '' | *[!0-9]* | 0) echo "sweep.sbatch: SHARDS must be a positive integer" >&2; exit 2 ;; esac
  # A bad sweep file is reported here, before anything is queued.
  "$TESTBENCH" sweep "$SWEEP" --dry-run >&2 || exit 2
  rm -rf "$OUT.shards"
  mkdir -p "$OUT.shards" "$OUT.logs"
  export SWEEP OUT SHARDS TESTBENCH FIGURES
  # shellcheck disable=SC2086
  array=$(SWEEP_TASK=shard sbatch --parsable --export=ALL --array="1-$SHARDS" --cpus-per-task="$CPUS" \
            --output="$OUT.logs/shard_%a.out" ${SBATCH_ARGS:-} "${BASH_SOURCE[0]}")
  array=${array%%;*}
  # shellcheck disable=SC2086
  merge=$(SWEEP_TASK=merge sbatch --parsable --export=ALL --dependency="afterany:$array" --cpus-per-task=1 \
            --output="$OUT.logs/merge.out" ${SBATCH_ARGS:-} "${BASH_SOURCE[0]}")
  echo "${array} ${merge%%;*}"
  exit 0
fi

case "$SWEEP_TASK" in
  shard)
    k=$SLURM_ARRAY_TASK_ID
    status=0
    "$TESTBENCH" sweep "$SWEEP" --shard "$k/$SHARDS" --out "$OUT.shards/shard_$k" \
      --jobs "${SLURM_CPUS_PER_TASK:-1}" --no-figures || status=$?
    # A shard's pass rate is not the sweep's: exit 1 is the merge's to say.
    [ "$status" -eq 1 ] && status=0
    exit "$status"
    ;;
  merge)
    figures=()
    [ "$FIGURES" = 0 ] && figures=(--no-figures)
    exec "$TESTBENCH" sweep-merge "$OUT.shards"/shard_* --out "$OUT" "${figures[@]}"
    ;;
  *)
    echo "sweep.sbatch: unknown SWEEP_TASK '$SWEEP_TASK'" >&2
    exit 2
    ;;
esac
