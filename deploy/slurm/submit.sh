#!/usr/bin/env bash
# Submit an `lsms montecarlo` study to Slurm: a job array of TASKS shards, then a merge job that
# starts when every task succeeded (and is cancelled if one failed).
#
#   deploy/slurm/submit.sh [--wait] TASKS RUNS OUT [lsms montecarlo flags: --test, --seed, ...]
#
# --wait blocks until the merge job ends and exits with its status. LSMS names the binary
# (default: lsms on PATH); it must be reachable from every node, as must OUT.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
wait=()
if [ "${1:-}" = "--wait" ]; then wait=(--wait); shift; fi
if [ $# -lt 3 ]; then
  echo "usage: $0 [--wait] TASKS RUNS OUT [lsms montecarlo flags]" >&2; exit 2
fi
tasks=$1 runs=$2 out=$3; shift 3
case "$tasks$runs" in *[!0-9]*) echo "TASKS and RUNS must be whole numbers" >&2; exit 2 ;; esac
if [ "$tasks" -lt 1 ] || [ "$tasks" -gt "$runs" ]; then
  echo "TASKS must be in [1, RUNS]" >&2; exit 2
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
export RUNS=$runs OUT=$out LSMS=${LSMS:-lsms}
array=$(sbatch --parsable --export=ALL --array=0-$((tasks - 1)) "$here/montecarlo.sbatch" "$@")
array=${array%%;*}
echo "submitted array job $array ($tasks tasks over $runs runs)"
sbatch --parsable "${wait[@]}" --export=ALL --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  "$here/merge.sbatch"
