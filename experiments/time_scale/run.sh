#!/usr/bin/env bash
# experiments/time_scale: what the time scale k does to unicycle herders (omega_max 2.84 rad per lab
# second, i.e. 2.84 k rad/s in the policy's time) against holonomic herders on the same seeds:
# 10H-100T C=3, E = 200, seeds 0..199, controller policy, the default idle rule and tracking law.
# Holonomic herders run at k = 1 only (their trajectory does not depend on k: tests/test_time_scale.py).
# The _l0.25 runs track the point l = 0.25 a.u. ahead of the axle instead of unicycle.yaml's 0.5: the
# best of l = 0.5, 0.35, 0.25, 0.15, 0.1 at k = 4 on held-out seeds 1000..1047 (screen below).
# Usage: experiments/time_scale/run.sh [name ...]   (default: all; names: ORDER below, and
# screen_holonomic, screen_k4_l<L> for L in 0.5 0.35 0.25 0.15 0.1). Records go to
# runs/time_scale/<name>/ (gitignored); nice -n 5, 2 workers.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
COMMON=(--herders 10 --targets 100 --obstacles 3 --episodes 200 --seed 0 --controller policy --no-progress --workers 2)
declare -A RUNS=(
  [holonomic]=""
  [unicycle_k1]="--herder-model unicycle --omega-max 2.84 --time-scale 1"
  [unicycle_k2]="--herder-model unicycle --omega-max 2.84 --time-scale 2"
  [unicycle_k4]="--herder-model unicycle --omega-max 2.84 --time-scale 4"
  [unicycle_k1_l0.25]="--herder-model unicycle --omega-max 2.84 --time-scale 1 --offset 0.25"
  [unicycle_k2_l0.25]="--herder-model unicycle --omega-max 2.84 --time-scale 2 --offset 0.25"
  [unicycle_k4_l0.25]="--herder-model unicycle --omega-max 2.84 --time-scale 4 --offset 0.25"
)
ORDER=(holonomic unicycle_k1 unicycle_k2 unicycle_k4 unicycle_k4_l0.25 unicycle_k2_l0.25 unicycle_k1_l0.25)
RUNS[screen_holonomic]="--episodes 48 --seed 1000"
for l in 0.5 0.35 0.25 0.15 0.1; do
  RUNS[screen_k4_l$l]="--episodes 48 --seed 1000 --herder-model unicycle --omega-max 2.84 --time-scale 4 --offset $l"
done
names=("$@")
[ ${#names[@]} -gt 0 ] || names=("${ORDER[@]}")
for name in "${names[@]}"; do
  [ -n "${RUNS[$name]+x}" ] || { echo "run.sh: unknown run $name (choose from ${ORDER[*]})" >&2; exit 2; }
  # shellcheck disable=SC2086
  nice -n 5 scripts/evaluate "${COMMON[@]}" ${RUNS[$name]} --out "runs/time_scale/$name"
done
