#!/usr/bin/env bash
# ROS lockstep 10H-100T steps/s: the ROS packages of git revision REV ("old") against the working
# tree ("new"), alternating launches so that load changes hit both alike.
#
# The old shepherd_sim and shepherd_herder sources are put first on PYTHONPATH (the core is the
# working tree's in both). Each launch is bench/lockstep_launch.py (world + the default herder
# processes, policy, 3 episodes of 300 steps): the median steps/s and latency p99.
#
# Usage (repository root, after source scripts/env.sh): bash bench/lockstep_ab.sh REV [ROUNDS=3]
set -euo pipefail
rev=${1:?usage: bash bench/lockstep_ab.sh REV [ROUNDS]}
rounds=${2:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/old"
for pkg in shepherd_sim shepherd_herder; do
  git archive "$rev" "ros2_ws/src/$pkg/$pkg" | tar -x -C "$work/old" --strip-components=3
done
echo "old = $rev ($(git rev-parse --short "$rev")), new = working tree ($(git rev-parse --short HEAD)$(git diff --quiet || echo +changes)); load $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq "$rounds"); do
  for v in old new; do
    pp=$PYTHONPATH
    [ "$v" = old ] && pp="$work/old:$PYTHONPATH"
    PYTHONPATH=$pp python bench/lockstep_launch.py "$v round $i" "$work/$v$i"
  done
done
