#!/bin/bash
# The merge of the shards that study-array.sbatch wrote into OUT/shards/ (run it as a job that depends
# on the array: sbatch --dependency=afterok:ARRAY_JOB_ID merge.sbatch OUT): writes the whole study into
# OUT (study.json, runs.csv, runs.json, summary.csv, summary.md, plots/), refusing shards of different
# studies and overlapping ones, and warning when some of the study's jobs are missing.
#SBATCH --job-name=tact-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=tact-merge-%j.out
set -euo pipefail
out=${1:?usage: sbatch --dependency=afterok:ARRAY_JOB_ID merge.sbatch OUT}
exec "${TACT:-tact}" study merge "$out"/shards/* --out "$out"
