#!/usr/bin/env bash
# The realtime table of issue 22 (item 5): 10H-100T C=3 over ROS in realtime through simulated motion
# capture (tests/mocap_sim.py) and `ros2 run shepherd_sim pose_bridge`, at 0 / 20 / 50 ms pose latency with
# 1% dropped poses, E = 10 seeds (0..9) per latency; unicycle herders (omega_max 2.84 rad/s, each on its
# own cmd_vel) and holonomic ones. Resumable (each finished episode is kept in the JSON). The stack runs
# at nice -10 because this 2-core machine was shared with evaluation jobs at nice 19 (the load is in the
# markdown). Usage: results/mocap_realtime/run.sh [unicycle|holonomic ...]   (default: both)
set -euo pipefail
cd "$(dirname "$0")/../.."
for model in "${@:-unicycle holonomic}"; do
  for m in $model; do
    nice -n -10 python bench/mocap_realtime.py --episodes 10 --latencies-ms 0,20,50 --drop-rate 0.01 \
      --herders 10 --targets 100 --obstacles 3 --herder-model "$m" \
      --out-json "results/mocap_realtime/$m.json" --out-md "results/mocap_realtime/$m.md"
  done
done
