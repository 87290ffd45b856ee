#!/usr/bin/env bash
# Their own heuristic herder (control_rules.py) in their env's step transcribed in numpy and in our
# core with config/sincro_open_field.yaml, on the cells of its boundary, and their step from our
# initial density. Usage: experiments/sincro_reference/run.sh   (writes results_*.txt here)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
source scripts/env.sh
HERE=experiments/sincro_reference
for cells in ${REFERENCE_CELLS:-8x100,9x100 5x49,6x49}; do
  python "$HERE/their_rule.py" --cells "$cells" --seeds 0..3 | tee "$HERE/results_${cells//,/_}.txt"
done
python "$HERE/their_rule.py" --cells 8x100,9x100 --seeds 0..3 --which theirs --density area \
  | tee "$HERE/results_8x100_9x100_theirs_area.txt"
