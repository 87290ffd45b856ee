#!/usr/bin/env bash
# results/hold: the hold phase (issue 24, items 1-2): 60 s past t_g, the committed policy, C = 3,
# the contain idle rule (config/herding.yaml) and today's follow rule (the baseline) on the same seeds.
# Resumable: each block of seeds is one scripts/evaluate run into <cell>/s<first>/ and is skipped
# when its results.json exists; the blocks run in the order below (the main cell first, the
# others interleaved), so a run cut short has every cell. Then
# python -m shepherd_core.evaluation.hold_report merges the blocks (hold.md, hold.json, PNGs).
# Usage: results/hold/run.sh   (from anywhere; nice 19; waits while /tmp/shepherd_quiet exists)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
HOLD=60
block() {  # cell herders targets rule first count
  local out="results/hold/$1/s$5"
  [[ -f $out/results.json ]] && return 0
  while [[ -e /tmp/shepherd_quiet ]]; do sleep 30; done
  nice -n 19 scripts/evaluate --herders "$2" --targets "$3" --obstacles 3 --seed "$5" --episodes "$6" \
    --controller policy --idle-behavior "$4" --hold-s $HOLD --chunk 4 --workers 2 --no-progress --out "$out"
}
c10() { block 10h100t_contain 10 100 contain "$1" 25; }
f10() { block 10h100t_follow 10 100 follow "$1" 25; }
c20() { block 20h200t_contain 20 200 contain "$1" 10; }
c50() { block 50h500t_contain 50 500 contain "$1" 2; }
f10 0; c10 0; c20 0; c10 25; f10 25; c10 50; c50 0; c10 75; c20 10; c10 100; c10 125; c20 20; c10 150
c10 175; c50 2; c20 30; f10 50; c20 40; f10 75; c50 4; f10 100; f10 125; f10 150; f10 175
python -m shepherd_core.evaluation.hold_report results/hold
