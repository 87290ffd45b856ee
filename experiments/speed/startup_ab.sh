#!/usr/bin/env bash
# The evaluator's start-up: 2 episodes of 10H-100T C=3, one process, an old tree against this one,
# alternating, after one warm-up run each (numba caches, the policy cache).
# Usage (repository root): experiments/speed/startup_ab.sh OLD_TREE [ROUNDS]
set -euo pipefail
old="$(cd "$1" && pwd)"; rounds="${2:-5}"; new="$(pwd)"
source scripts/env.sh >/dev/null 2>&1
out="$(mktemp -d)"
run() {  # run TREE: one evaluator process of TREE's core; prints its wall s
  local s e
  s=$(date +%s.%N)
  (cd "$1" && PYTHONPATH="$1/ros2_ws/src/shepherd_core:${PYTHONPATH:-}" python -m shepherd_core.evaluation.evaluate \
    --herders 10 --targets 100 --obstacles 3 --episodes 2 --seed 0 --controller policy --workers 1 \
    --no-progress --out "$out/run" > "$out/log" 2>&1)
  e=$(date +%s.%N)
  echo "$e - $s" | bc
}
run "$old" > /dev/null; run "$new" > /dev/null
for r in $(seq "$rounds"); do
  echo "round $r old $(run "$old") new $(run "$new")"
done
rm -rf "$out"
