#!/usr/bin/env bash
# Merge the parts of a sharded `lsms montecarlo` study (run after the array: --dependency=afterok).
# A missing or truncated part fails the job with the shards to run again and their command.
#SBATCH --job-name=lsms-montecarlo-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%x-%j.out
set -euo pipefail
: "${OUT:?set OUT, the study directory}"
exec "${LSMS:-lsms}" montecarlo merge "$OUT"
