#!/usr/bin/env bash
# One shard of an `lsms montecarlo` study per task of a Slurm job array.
#
#   RUNS=1000000 OUT=/shared/study sbatch --export=ALL,RUNS,OUT --array=0-99 \
#       deploy/slurm/montecarlo.sbatch --test all --seed 1 [--dispersions FILE.toml]
#
# Task I of N computes exactly the runs of shard I/N into $OUT/part-I.parquet (a task run again
# reproduces its part); `lsms montecarlo merge $OUT` (merge.sbatch, or submit.sh for both) gives the
# table a single local study gives. OUT must be a directory every node sees.
#SBATCH --job-name=lsms-montecarlo
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
: "${RUNS:?set RUNS, the number of runs of the whole study}"
: "${OUT:?set OUT, the study directory}"
: "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=0-(N-1)}"
exec "${LSMS:-lsms}" montecarlo --runs "$RUNS" --out "$OUT" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" "$@"
