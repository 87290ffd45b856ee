#!/usr/bin/env bash
# The twin guard screen (README.md here): one scripts/twin episode per setting and seed, omni robots
# at k = 2, 0.3 m/a.u., r = 0.3 a.u., 1% drops, 3H-6T C=1; prints t_g, contacts per kind and the
# closest gaps (m). Usage: experiments/twin_guard/run.sh SEED LATENCY_MS [scripts/twin args...]
# e.g. run.sh 2 50 --guard-target-drift 1      run.sh 2 50 --herding-file h15.yaml (guard_gain 15)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
source scripts/env.sh
seed="$1" ms="$2"; shift 2
out="runs/twin_guard/s${seed}_${ms}ms_$(date -u +%H%M%S)"
scripts/twin --herders 3 --targets 6 --obstacles 1 --seed "$seed" --scale 0.3 --time-scale 2 --kinematics omni \
  --radius-au 0.3 --latency-ms "$ms" --drop-rate 0.01 --timeout-s 120 --out "$out" --log-every-s 1000 "$@" | grep "seed $seed:" || true
python -c "import json, sys; d = json.loads(open(sys.argv[1]).readline()); \
print({k: round(v, 3) for k, v in d['min_gap_m'].items()}, d['contact_steps'])" "$out/episodes.jsonl"
