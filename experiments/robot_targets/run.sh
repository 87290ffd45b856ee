#!/usr/bin/env bash
# The committed commands of experiments/robot_targets/README.md (issue 39, item 4: robot targets in
# the core): the effective diffusion of free target robots (MSD fit) and 5H-10T C=1, E = 50 (seeds
# 0..49), the committed policy, unicycle herders, robot targets against point targets, at k = 1 and at
# a Burger's k = 11 (0.3 m/a.u.; --time-scale needs the time-scale branch, which limits the herders'
# omega by k x omega_max). Outputs under runs/robot_targets/ (not committed).
# Usage: experiments/robot_targets/run.sh [name ...]   (default: all, in this order)
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/env.sh
OUT=runs/robot_targets
E=(--herders 5 --targets 10 --obstacles 1 --episodes 50 --controller policy --workers 1 --no-progress)
declare -A RUNS=(
  [holo_points_k1]="${E[*]} --herder-model holonomic --target-model points"
  [holo_robots_k1]="${E[*]} --herder-model holonomic --target-model unicycle_robots"
  [uni_points_k1]="${E[*]} --herder-model unicycle --target-model points"
  [uni_robots_k1]="${E[*]} --herder-model unicycle --target-model unicycle_robots"
  [uni_points_k11]="${E[*]} --herder-model unicycle --target-model points --time-scale 11"
  [uni_robots_k11]="${E[*]} --herder-model unicycle --target-model unicycle_robots --time-scale 11 --target-noise-gain 1.23"
  [uni_points_r03_k11]="${E[*]} --herder-model unicycle --target-model points --time-scale 11 --herder-radius 0.3 --target-radius 0.3"
  [uni_robots_r03_k11]="${E[*]} --herder-model unicycle --target-model unicycle_robots --time-scale 11 --target-noise-gain 1.23 --herder-radius 0.3 --target-radius 0.3"
)
ORDER=(diffusion holo_points_k1 holo_robots_k1 uni_points_k1 uni_robots_k1 uni_points_k11 uni_robots_k11
  uni_points_r03_k11 uni_robots_r03_k11)
for name in "${@:-${ORDER[@]}}"; do
  if [ "$name" = diffusion ]; then
    python -m shepherd_core.studies.robot_diffusion --time-scale 1 --robots 4000 --duration 60 --points \
      --out "$OUT/diffusion_k1.json"
    python -m shepherd_core.studies.robot_diffusion --time-scale 11 --robots 4000 --duration 60 --points \
      --gain 1.23 --out "$OUT/diffusion_k11.json"
    continue
  fi
  # shellcheck disable=SC2086
  scripts/evaluate ${RUNS[$name]} --out "$OUT/$name"
done
