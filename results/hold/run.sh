#!/usr/bin/env bash
# results/hold: the hold phase (issue 24, items 1-2): 60 s past t_g, the committed policy, C = 3,
# the contain idle rule against today's follow rule (the baseline) on the same seeds.
# Resumable: each block of seeds is one scripts/evaluate run into <cell>/s<first>/ and is skipped
# when its results.json exists; blocks are interleaved so that a cut-short run has every cell.
# Then python -m shepherd_core.evaluation.hold_report merges the blocks (hold.md, hold.json, PNGs).
# Usage: results/hold/run.sh [ROUNDS]   (run from anywhere; nice 19; waits while /tmp/shepherd_quiet exists)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
ROUNDS=${1:-8}
HOLD=60
block() {  # cell herders targets rule first count
  local out="results/hold/$1/s$5"
  [[ -f $out/results.json ]] && return 0
  while [[ -e /tmp/shepherd_quiet ]]; do sleep 30; done
  nice -n 19 scripts/evaluate --herders "$2" --targets "$3" --obstacles 3 --seed "$5" --episodes "$6" \
    --controller policy --idle-behavior "$4" --hold-s $HOLD --chunk 4 --workers 2 --no-progress --out "$out"
}
for ((r = 0; r < ROUNDS; r++)); do
  block 10h100t_contain 10 100 contain $((25 * r)) 25
  block 10h100t_follow 10 100 follow $((25 * r)) 25
  block 20h200t_contain 20 200 contain $((10 * r)) 10
  block 50h500t_contain 50 500 contain $((2 * r)) 2
done
python -m shepherd_core.evaluation.hold_report results/hold
