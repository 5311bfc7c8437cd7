#!/usr/bin/env bash
# A robot cell driven by dcf from the shell: ask for a point, run the cell on it, tell the
# score, until the run is finished. No R process lives between two calls; the memory holds
# the whole state. Usage: robot-cell-loop.sh MEMORY_URL [SEED] [INIT INFILL FINAL]
# DCF (the command that runs dcf's CLI) and CELL (the cell program) may be set outside.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
memory=$1
seed=${2:-1}
init=${3:-10}
infill=${4:-20}
final=${5:-10}
DCF=${DCF:-"Rscript $(Rscript -e 'cat(system.file("bin", "dcf", package = "dcf"))')"}
CELL=${CELL:-"python3 $here/robot-cell.py"}
total=$((init + infill + final))

for ((i = 1; i <= total; i++)); do
  # run_id, iteration, phase, then speed, force and depth, as shell variables.
  eval "$($DCF ask --task "robot cell" --space "$here/robot-cell-space.R" --seed "$seed" \
    --init "$init" --infill "$infill" --final "$final" --transfer 0 \
    --format env --memory "$memory")"
  score=$($CELL "speed=$speed" "force=$force" "depth=$depth")
  $DCF tell --run "$run_id" --iteration "$iteration" --phase "$phase" --score "$score" \
    --memory "$memory" >/dev/null
done
$DCF status --run "$run_id" --memory "$memory"
