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
declare -A RUNS=(
  [search_xi2.5]="${E[*]} --episodes 200 --controller policy --sensing-radius 2.5 --idle-behavior search"
  [search_xi5]="${E[*]} --episodes 200 --controller policy --sensing-radius 5 --idle-behavior search"
  [search_xi2.5_s1000]="${E[*]} --episodes 100 --seed 1000 --controller policy --sensing-radius 2.5 --idle-behavior search"
  [follow_xi2.5_s1000]="${E[*]} --episodes 100 --seed 1000 --controller policy --sensing-radius 2.5 --idle-behavior follow"
  [follow_xi2.5]="${E[*]} --episodes 200 --controller policy --sensing-radius 2.5 --idle-behavior follow"
  [vortex_search_xi2.5]="${E[*]} --episodes 200 --controller vortex --sensing-radius 2.5 --idle-behavior search"
)
ORDER=(search_xi2.5 search_xi5 search_xi2.5_s1000 follow_xi2.5_s1000 follow_xi2.5 vortex_search_xi2.5)
for name in "${@:-${ORDER[@]}}"; do
  while [ -e /tmp/shepherd_quiet ]; do sleep 30; done
  echo "== $name: scripts/evaluate ${RUNS[$name]} --out results/sensing_memory/$name"
  # shellcheck disable=SC2086
  nice -n 19 scripts/evaluate ${RUNS[$name]} --out "results/sensing_memory/$name"
done
nice -n 19 python results/sensing_memory/plot.py
