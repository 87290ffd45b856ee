#!/usr/bin/env bash
# ROS lockstep 10H-100T steps/s by herder nodes per process (the launcher's --herders-per-process K),
# rounds alternating over K so that load changes hit every K alike.
#
# Each launch: `python -m shepherd_bringup.launcher --episodes 3 --max-steps 300 --no-record
# --herders-per-process K` (world + ceil(10 / K) herder processes, policy); prints the median
# steps/s and latency p99 over its 3 episodes.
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
    python -m shepherd_bringup.launcher --episodes 3 --max-steps 300 --no-record --no-analyze --no-animate \
      --progress-every 1e9 --herders-per-process "$k" --out "$work/k$k-$i" > "$work/k$k-$i.log" 2>&1
    python - "$work/k$k-$i/metrics.jsonl" "$k" "$i" <<'EOF'
import json, statistics, sys
r = [json.loads(line) for line in open(sys.argv[1])]
print(f"K={sys.argv[2]} round {sys.argv[3]}: {statistics.median(x['steps_per_s'] for x in r):.1f} steps/s, "
      f"latency p99 {statistics.median(x['latency_ms_p99'] for x in r):.2f} ms")
EOF
  done
done
echo "load $(cut -d' ' -f1-3 /proc/loadavg)"
