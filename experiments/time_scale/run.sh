#!/usr/bin/env bash
# experiments/time_scale: what the time scale k does to unicycle herders (omega_max 2.84 rad per lab
# second, i.e. 2.84 k rad/s in the policy's time) against holonomic herders on the same seeds:
# 10H-100T C=3, E = 200, seeds 0..199, controller policy, the default idle rule and tracking law.
# Holonomic herders run at k = 1 only (their trajectory does not depend on k: tests/test_time_scale.py).
# Usage: experiments/time_scale/run.sh [name ...]   (default: all; names: holonomic unicycle_k1
# unicycle_k2 unicycle_k4). Records go to runs/time_scale/<name>/ (gitignored); nice -n 5, 2 workers.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
COMMON=(--herders 10 --targets 100 --obstacles 3 --episodes 200 --seed 0 --controller policy --no-progress --workers 2)
declare -A RUNS=(
  [holonomic]=""
  [unicycle_k1]="--herder-model unicycle --omega-max 2.84 --time-scale 1"
  [unicycle_k2]="--herder-model unicycle --omega-max 2.84 --time-scale 2"
  [unicycle_k4]="--herder-model unicycle --omega-max 2.84 --time-scale 4"
)
ORDER=(holonomic unicycle_k1 unicycle_k2 unicycle_k4)
names=("$@")
[ ${#names[@]} -gt 0 ] || names=("${ORDER[@]}")
for name in "${names[@]}"; do
  [ -n "${RUNS[$name]+x}" ] || { echo "run.sh: unknown run $name (choose from ${ORDER[*]})" >&2; exit 2; }
  # shellcheck disable=SC2086
  nice -n 5 scripts/evaluate "${COMMON[@]}" ${RUNS[$name]} --out "runs/time_scale/$name"
done
