#!/usr/bin/env bash
# One screen run of the quick preset's 128-step layout with extra trainer flags, then its time to 99%.
#   experiments/training/screen.sh NAME SEED [EXTRA TRAINER FLAGS...]
# Trains `scripts/train --preset quick --num-steps 128 --num-minibatches 32 --seed SEED EXTRA
# --run-dir runs/screen/NAME_sSEED` (the quick preset as it was before this screen chose 64-step
# rollouts: 256 envs x 128 steps, 32 minibatches of 1024; EXTRA overrides it), then
# `scripts/validate_1h1t time-to-99 --episodes 200 --every 1 --stop-at-first` on its snapshots,
# and prints one line: NAME, seed, env steps/s, the first snapshot at 99% (steps, training wall s).
# Two at a time on a 2-core machine (one core each): screen_batch.sh runs a list of them.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$here"
# shellcheck source=/dev/null
source scripts/env.sh
name="$1"; seed="$2"; shift 2
run="runs/screen/${name}_s${seed}"
rm -rf "$run"; mkdir -p "$run"
scripts/train --preset quick --num-steps 128 --num-minibatches 32 --seed "$seed" "$@" --run-dir "$run" --no-progress > "$run/train.log" 2>&1
scripts/validate_1h1t time-to-99 --run-dir "$run" --episodes 200 --every 1 --stop-at-first \
  --out "$run/t99" --no-progress > "$run/t99.log" 2>&1
python experiments/training/screen_summary.py "$name" "$seed" "$run"
