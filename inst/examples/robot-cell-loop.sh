#!/usr/bin/env bash
# A robot cell driven by dcf from the shell: ask for a point, run the cell on it, tell the
# score, until the run is finished. No R process lives between two calls; the memory holds
# the whole state. Usage: robot-cell-loop.sh MEMORY_URL [SEED] [INIT INFILL FINAL]
# DCF (the command that runs dcf's CLI) and CELL (the cell program) may be set outside:
# each is an executable file (its path may hold spaces) or a command line split at blanks
# ("Rscript /opt/dcf/bin/dcf").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
memory=$1
seed=${2:-1}
init=${3:-10}
infill=${4:-20}
final=${5:-10}
total=$((init + infill + final))

# A command given outside, as an array: every word stays one argument, however it is spelt.
command_of() {
  local words
  if [[ -x "$1" ]]; then printf '%s\0' "$1"; return; fi
  read -ra words <<< "$1"
  printf '%s\0' "${words[@]}"
}
if [[ -n "${DCF:-}" ]]; then
  mapfile -d '' dcf < <(command_of "$DCF")
else
  dcf=(Rscript "$(Rscript -e 'cat(system.file("bin", "dcf", package = "dcf"))')")
fi
if [[ -n "${CELL:-}" ]]; then
  mapfile -d '' cell < <(command_of "$CELL")
else
  cell=(python3 "$here/robot-cell.py")
fi

for ((i = 1; i <= total; i++)); do
  # run_id, iteration, phase, then speed, force and depth, as shell variables. Read first,
  # evaluated after: an ask that fails stops the loop here (set -e), rather than have its
  # error text run as commands.
  proposal=$("${dcf[@]}" ask --task "robot cell" --space "$here/robot-cell-space.R" \
    --seed "$seed" --init "$init" --infill "$infill" --final "$final" --transfer 0 \
    --format env --memory "$memory")
  eval "$proposal"
  score=$("${cell[@]}" "speed=$speed" "force=$force" "depth=$depth")
  "${dcf[@]}" tell --run "$run_id" --iteration "$iteration" --phase "$phase" --score "$score" \
    --memory "$memory" >/dev/null
done
"${dcf[@]}" status --run "$run_id" --memory "$memory"
