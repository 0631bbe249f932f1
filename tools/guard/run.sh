#!/usr/bin/env bash
# Guard outputs of binary $1 into directory $2.
set -u
B=$(realpath "$1"); mkdir -p "$2"; O=$(realpath "$2"); cd "$(dirname "$0")"
# CSV on stdout: `sweep --format csv` (binaries before 2026-12-21: `sweep --csv`).
if $B sweep --help | grep -q -- --format; then CSV="--format csv"; else CSV="--csv"; fi
$B transitions --json > $O/transitions.json
$B transitions --json --model sheave > $O/transitions_sheave.json
$B geometry --json > $O/geometry.json
$B sweep --joint elbow --from -45 --to 45 --step 1 $CSV > $O/sweep_elbow.csv
$B sweep --joint shoulder --from -40 --to 40 --step 1 $CSV > $O/sweep_shoulder.csv
$B sweep --joint shoulder --from -40 --to 40 --step 1 $CSV --pulley-radius 0.02 --model sheave > $O/sweep_shoulder_sheave.csv
$B suite --json > $O/suite_hw.json
$B suite --json --profile ideal > $O/suite_ideal.json
$B suite --json --model sheave > $O/suite_sheave.json
$B suite --json --test all --fault cut:B@40 > $O/suite_fault.json
$B suite > $O/suite_table.txt
$B validate --json > $O/validate.json
$B validate --json --pulley-radius 0 > $O/validate_r0.json
$B validate --json --model sheave > $O/validate_sheave.json
$B run --trajectory traj.csv --json > $O/run.json
$B run --trajectory traj.csv --csv $O/run_log.csv > $O/run_table.txt
rm -rf $O/mc; $B montecarlo --runs 12 --test all --seed 1 --jobs 2 --out $O/mc --json > $O/mc.json 2>/dev/null
$B montecarlo --runs 12 --test all --seed 1 --rerun 3 --json > $O/mc_rerun.json 2>/dev/null
