#!/usr/bin/env bash
# ROS lockstep 10H-100T steps/s by herder nodes per process (the launcher's --herders-per-process K),
# rounds alternating over K so that load changes hit every K alike.
#
# Each launch is bench/lockstep_launch.py with --herders-per-process K (world + ceil(10 / K)
# herder processes, policy, 3 episodes of 300 steps): the median steps/s and latency p99.
#
# Usage (repository root, after source scripts/env.sh): bash bench/lockstep_per_process.sh [ROUNDS=3] [K ...=5 4 3 10]
set -euo pipefail
rounds=${1:-3}
shift || true
ks=${*:-5 4 3 10}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "git $(git rev-parse --short HEAD)$(git diff --quiet || echo +changes); load $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) cores"
for i in $(seq "$rounds"); do
  for k in $ks; do
    python bench/lockstep_launch.py "K=$k round $i" "$work/k$k-$i" --herders-per-process "$k"
  done
done
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
