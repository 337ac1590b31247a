#!/bin/bash
# One shard of a `tact study` per task of a Slurm job array; merge.sbatch merges them once every task
# has succeeded (docs/python.md, "Studies on a cluster"):
#
#   jid=$(sbatch --parsable --array=0-7 study-array.sbatch out/study \
#           --tasks tray,ironing --controllers superposition,qp-strict,qp-weighted \
#           --scenarios early-inattentive,walk-through,intrude --seeds 16)
#   sbatch --dependency=afterok:$jid merge.sbatch out/study
#
# The array task i of N (--array=0-(N-1), any throttle %K) runs
#   tact study ARGS... --shard i/N --jobs CPUS --out OUT/shards/i
# the jobs i, i + N, i + 2N, ... of the study's job order, on the task's CPUs. The shards together hold
# every job once, whatever N; the merge equals the one-process `tact study ARGS... --out OUT`, run for
# run. `tact` is looked up on PATH (or set TACT=/path/to/tact).
#SBATCH --job-name=tact-study
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=tact-study-%A_%a.out
set -euo pipefail
out=${1:?usage: sbatch --array=0-(N-1) study-array.sbatch OUT TACT-STUDY-ARGS...}
shift
i=${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array=0-(N-1)}
n=${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT is not set}
# The shard index is the task id, so the array's ids must be 0, 1, ..., N-1.
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-$((n - 1))}" != $((n - 1)) ]; then
  echo "study-array.sbatch: the array must be --array=0-$((n - 1)) (its ids are" \
    "${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX}, $n tasks)" >&2
  exit 2
fi
exec "${TACT:-tact}" study "$@" --shard "$i/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$out/shards/$i"
