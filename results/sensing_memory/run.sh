#!/usr/bin/env bash
# results/sensing_memory (issue 24, item 3): the `search` idle rule (each herder's own coverage
# map) against `follow` (a sweep with no memory) under limited sensing, 10H-100T C=3, the
# committed policy (and the vortex heuristic), each command writing
# results/sensing_memory/<name>/{results.json,summary.md}; then the plot (plot.py).
# Every run: nice -n 19, and it waits while /tmp/shepherd_quiet exists (shared 2-core machine).
# Usage: results/sensing_memory/run.sh [name ...]   (default: all, in this order)
set -euo pipefail
cd "$(dirname "$0")/../.."
E=(--herders 10 --targets 100 --obstacles 3 --no-progress)
# 50 or 100 seeds per part, so that a part that has finished is kept (plot.py joins the parts)
declare -A RUNS=()
for k in 0 1 2 3; do
  RUNS[search_xi2.5_p$k]="${E[*]} --episodes 50 --seed $((50 * k)) --controller policy --sensing-radius 2.5 --idle-behavior search"
  RUNS[search_xi5_p$k]="${E[*]} --episodes 50 --seed $((50 * k)) --controller policy --sensing-radius 5 --idle-behavior search"
  RUNS[vortex_search_xi2.5_p$k]="${E[*]} --episodes 50 --seed $((50 * k)) --controller vortex --sensing-radius 2.5 --idle-behavior search"
done
for k in 0 1; do
  RUNS[search_xi2.5_s1000_p$k]="${E[*]} --episodes 50 --seed $((1000 + 50 * k)) --controller policy --sensing-radius 2.5 --idle-behavior search"
  RUNS[follow_xi2.5_s1000_p$k]="${E[*]} --episodes 50 --seed $((1000 + 50 * k)) --controller policy --sensing-radius 2.5 --idle-behavior follow"
done
# follow at xi = 2.5, seeds 0..199, re-run on this branch: must equal results/robust/sensing/10h100t_c3_xi2.5 record for record
RUNS[follow_xi2.5]="${E[*]} --episodes 200 --controller policy --sensing-radius 2.5 --idle-behavior follow"
ORDER=(search_xi2.5_p{0..3} search_xi2.5_s1000_p{0,1} search_xi5_p{0..3} follow_xi2.5_s1000_p{0,1} follow_xi2.5
  vortex_search_xi2.5_p{0..3})
for name in "${@:-${ORDER[@]}}"; do
  while [ -e /tmp/shepherd_quiet ]; do sleep 30; done
  echo "== $name: scripts/evaluate ${RUNS[$name]} --out results/sensing_memory/$name"
  # shellcheck disable=SC2086
  nice -n 19 scripts/evaluate ${RUNS[$name]} --out "results/sensing_memory/$name"
done
nice -n 19 python results/sensing_memory/plot.py
