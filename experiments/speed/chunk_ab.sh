#!/usr/bin/env bash
# 1000 episodes 10H-100T C=3, --workers 2, for several --chunk values, alternating; wall of each run.
# Usage (repository root): experiments/speed/chunk_ab.sh [ROUNDS] [CHUNK ...]
set -euo pipefail
rounds="${1:-2}"; shift || true
chunks=("${@:-128 192 256 384}")
read -r -a chunks <<< "${chunks[*]}"
source scripts/env.sh >/dev/null 2>&1
out="$(mktemp -d)"
for r in $(seq "$rounds"); do
  for c in "${chunks[@]}"; do
    s=$(date +%s.%N)
    scripts/evaluate --herders 10 --targets 100 --obstacles 3 --episodes 1000 --seed 0 --controller policy \
      --workers 2 --chunk "$c" --no-progress --out "$out/c$c" > "$out/log" 2>&1
    e=$(date +%s.%N)
    echo "round $r chunk $c wall $(echo "$e - $s" | bc) load $(cut -d' ' -f1 /proc/loadavg)"
  done
done
rm -rf "$out"
