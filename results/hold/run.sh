#!/usr/bin/env bash
# results/hold: the hold phase (issue 24, items 1-2): 60 s past t_g, the committed policy, C = 3,
# the contain idle rule (config/herding.yaml) and today's follow rule (the baseline) on the same seeds.
# Resumable: each block of seeds is one scripts/evaluate run into <cell>/s<first>/, skipped when its
# results.json exists or another runner holds its .running mark. Two lists that two runners can
# work through side by side: `main` (10H-100T contain, seeds 0..199) and `side` (20H-200T and
# 50H-500T contain, the follow baseline), and `big` (20H-200T to 200 seeds, then 50H-500T); with no
# argument all in turn. Then
# python -m shepherd_core.studies.hold_report merges the blocks (hold.md, hold.json, PNGs).
# Usage: results/hold/run.sh [main|side|big]   (from anywhere; nice 19; waits while /tmp/shepherd_quiet exists)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
HOLD=60
block() {  # cell herders targets rule first count
  local out="results/hold/$1/s$5"
  [[ -f $out/results.json || -e $out/.running ]] && return 0
  while [[ -e /tmp/shepherd_quiet ]]; do sleep 30; done
  mkdir -p "$out" && touch "$out/.running"
  nice -n 19 scripts/evaluate --herders "$2" --targets "$3" --obstacles 3 --seed "$5" --episodes "$6" \
    --controller policy --idle-behavior "$4" --hold-s $HOLD --chunk 4 --workers 2 --no-progress --out "$out" ||
    { rm -f "$out/.running"; return 1; }
  rm -f "$out/.running"
}
c10() { block 10h100t_contain 10 100 contain "$1" 25; }
f10() { block 10h100t_follow 10 100 follow "$1" 25; }
c20() { block 20h200t_contain 20 200 contain "$1" 10; }
c50() { block 50h500t_contain 50 500 contain "$1" 2; }
main() { for s in 0 25 50 75 100 125 150 175; do c10 $s; done; }
side() {
  c20 0; c50 0; f10 0; f10 25; c20 10; c20 20; c50 2; c20 30; f10 50; c20 40; f10 75; c50 4
  for s in 100 125 150 175; do f10 $s; done
}
big() {  # 20H-200T to E = 200, then 50H-500T as far as it gets (both resumable)
  for s in $(seq 20 10 190); do c20 $s; done
  for s in $(seq 2 2 198); do c50 $s; done
}
case "${1:-all}" in
  main) main ;;
  side) side ;;
  big) big ;;
  all) main && side && big ;;
  *) echo "usage: results/hold/run.sh [main|side|big]" >&2 && exit 2 ;;
esac
scripts/_module shepherd_core.studies.hold_report results/hold
