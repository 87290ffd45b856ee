#!/usr/bin/env bash
# The README's main job, short (--max-steps 200), with the policy cache cold (an empty
# SHEPHERD_CACHE_DIR: each of the 10 herder nodes reads the TorchScript file with torch) and warm
# (one earlier load filled it), alternating; wall of each run, start to exit.
# Usage (repository root): experiments/speed/main_job_startup.sh [ROUNDS]
set -euo pipefail
rounds="${1:-2}"
scripts/setup > /dev/null
warm="$(mktemp -d)"; out="$(mktemp -d)"
SHEPHERD_CACHE_DIR="$warm" bash -c 'source scripts/env.sh >/dev/null 2>&1; python -m shepherd_core.kernels --warm' > /dev/null
run() {  # run CACHE_DIR: one short main job; prints its wall s
  local s e
  s=$(date +%s.%N)
  rm -rf "$out/rec"
  SHEPHERD_CACHE_DIR="$1" scripts/run_main --max-steps 200 --out "$out/rec" > "$out/log" 2>&1 || { tail -3 "$out/log" >&2; echo failed; return; }
  e=$(date +%s.%N)
  echo "$e - $s" | bc
}
for r in $(seq "$rounds"); do
  cold="$(mktemp -d)"
  echo "round $r cold $(run "$cold") warm $(run "$warm")"
  rm -rf "$cold"
done
rm -rf "$warm" "$out"
