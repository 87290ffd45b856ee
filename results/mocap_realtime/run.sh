#!/usr/bin/env bash
# The realtime table of issue 22 (item 5): 3H-6T C=1 (three TurtleBot-like herders, the worked example of
# docs/real-robots.md) over ROS in realtime through simulated motion capture (tests/mocap_sim.py) and `ros2 run shepherd_sim pose_bridge`, at 0 / 20 / 50 ms pose latency with
# 1% dropped poses, E = 10 seeds (0..9) per latency; unicycle herders (omega_max 2.84 rad/s, each on its
# own cmd_vel) and holonomic ones. Resumable (each finished episode is kept in the JSON). The stack runs
# at nice -10 because this 2-core machine was shared with evaluation jobs at nice 19 (the load is in the
# markdown). Not 10H-100T: simulated mocap publishes one PoseStamped per agent per 10 ms, 11000 rclpy
# messages/s in and out at 110 agents, more than this 2-core machine carries (pose age p50 352 ms,
# 28197 stale events in the one episode tried). Usage: results/mocap_realtime/run.sh [unicycle|holonomic|rerun9 ...]
# (default: unicycle holonomic). rerun9: the one episode that did not gather (holonomic, seed 9, 0 ms),
# five times more with every process's log kept (holonomic_seed9_rerun<k>.json/.md; logs in /tmp/seed9_rerun<k>).
set -euo pipefail
cd "$(dirname "$0")/../.."
# the same seeds in the evaluator (no ROS, no mocap): the reference t_g
for m in unicycle holonomic; do
  scripts/evaluate --herders 3 --targets 6 --obstacles 1 --episodes 10 --controller policy --no-progress \
    --herder-model "$m" --out "results/mocap_realtime/evaluator_$m"
done
if [ "${1:-}" = rerun9 ]; then
  for k in 1 2 3 4 5; do
    nice -n -10 python bench/mocap_realtime.py --seeds 9 --latencies-ms 0 --drop-rate 0.01 --herders 3 --targets 6 \
      --obstacles 1 --herder-model holonomic --timeout 400 --keep-logs "/tmp/seed9_rerun$k" \
      --out-json "results/mocap_realtime/holonomic_seed9_rerun$k.json" --out-md "results/mocap_realtime/holonomic_seed9_rerun$k.md"
  done
  exit 0
fi
for model in "${@:-unicycle holonomic}"; do
  for m in $model; do
    nice -n -10 python bench/mocap_realtime.py --episodes 10 --latencies-ms 0,20,50 --drop-rate 0.01 \
      --herders 3 --targets 6 --obstacles 1 --herder-model "$m" \
      --out-json "results/mocap_realtime/$m.json" --out-md "results/mocap_realtime/$m.md"
  done
done
