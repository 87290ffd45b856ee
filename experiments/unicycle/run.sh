#!/usr/bin/env bash
# The committed commands of experiments/unicycle/README.md (issue 22, the core half): E = 200
# episodes, seeds 0..199, the committed policy, the default idle rule (follow), each command
# writing experiments/unicycle/records/<name>/{results.json,summary.md}. Every run: nice -n 19, and it waits
# while /tmp/shepherd_quiet exists (someone is benchmarking on this shared 2-core machine).
# Usage: experiments/unicycle/run.sh [name ...]   (default: all, in this order)
set -euo pipefail
cd "$(dirname "$0")/../.."
E10=(--herders 10 --targets 100 --obstacles 3 --episodes 200 --controller policy --no-progress)
E1=(--herders 1 --targets 1 --obstacles 1 --episodes 200 --controller policy --no-progress)
PLAIN=(--law point_offset --offset 0.5 --no-reverse --no-slow-on-turn --observe axle --command-limit box --reverse-hysteresis 0)
BEST=(--law point_offset --offset 0.5 --no-reverse --no-slow-on-turn --observe offset --command-limit box --reverse-hysteresis 0)
# the default since the reversing commit: BEST, reversing with hysteresis, the policy's output limited in norm
REV=(--law point_offset --offset 0.5 --reverse --reverse-hysteresis 0.5 --no-slow-on-turn --observe offset --command-limit disc)
UNICYCLE_MODEL=experiments/unicycle/models/driving_policy_unicycle.pt
HEADING_MODEL=experiments/unicycle/models/driving_policy_unicycle_heading.pt  # observes its driving direction (frame_heading)
HEADING_L01_MODEL=experiments/unicycle/models/driving_policy_unicycle_heading_l01.pt  # the same, trained with l = 0.1
declare -A RUNS=(
  [holonomic_10h100t]="${E10[*]}"
  [best_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]}"
  [best_w1_10h100t]="${E10[*]} --herder-model unicycle --omega-max 1.0 ${BEST[*]}"
  [plain_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${PLAIN[*]}"
  [holonomic_1h1t]="${E1[*]}"
  [best_w284_1h1t]="${E1[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]}"
  [reverse_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${PLAIN[*]} --reverse"
  [slow_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${PLAIN[*]} --slow-on-turn"
  [offset035_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]} --offset 0.35"
  [heading_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]} --law heading"
  [plain_w1_10h100t]="${E10[*]} --herder-model unicycle --omega-max 1.0 ${PLAIN[*]}"
  [speed113_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]} --unicycle-speed 11.3137"
  # the policy trained with unicycle kinematics (4e7 steps; README, "A policy trained with unicycle kinematics")
  [trained40m_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]} --model $UNICYCLE_MODEL"
  [trained40m_w1_10h100t]="${E10[*]} --herder-model unicycle --omega-max 1.0 ${BEST[*]} --model $UNICYCLE_MODEL"
  [trained40m_w284_1h1t]="${E1[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]} --model $UNICYCLE_MODEL"
  # reversing with hysteresis and the disc limit (README, "Reversing with hysteresis"), the holonomic policy
  [revdisc_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]}"
  [revdisc_w1_10h100t]="${E10[*]} --herder-model unicycle --omega-max 1.0 ${REV[*]}"
  [revdisc_w284_1h1t]="${E1[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]}"
  [disc_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${BEST[*]} --command-limit disc"
  [revbox_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --command-limit box"
  [revdisc_trained40m_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --model $UNICYCLE_MODEL"
  [revdisc_trained40m_w284_1h1t]="${E1[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --model $UNICYCLE_MODEL"
  # the policy that also observes its driving direction, trained with the default law (REV)
  [headingobs40m_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --model $HEADING_MODEL"
  [headingobs40m_w284_1h1t]="${E1[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --model $HEADING_MODEL"
  [headingobs40m_l01_w284_10h100t]="${E10[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --offset 0.1 --model $HEADING_L01_MODEL"
  [headingobs40m_l01_w284_1h1t]="${E1[*]} --herder-model unicycle --omega-max 2.84 ${REV[*]} --offset 0.1 --model $HEADING_L01_MODEL"
  # held-out seeds 1000..1199, both herder models
  [holonomic_10h100t_heldout]="${E10[*]} --seed 1000"
  [revdisc_w284_10h100t_heldout]="${E10[*]} --seed 1000 --herder-model unicycle --omega-max 2.84 ${REV[*]}"
  [best_w284_10h100t_heldout]="${E10[*]} --seed 1000 --herder-model unicycle --omega-max 2.84 ${BEST[*]}"
)
ORDER=(holonomic_10h100t best_w284_10h100t best_w1_10h100t plain_w284_10h100t holonomic_1h1t best_w284_1h1t
  reverse_w284_10h100t slow_w284_10h100t offset035_w284_10h100t heading_w284_10h100t plain_w1_10h100t
  speed113_w284_10h100t trained40m_w284_10h100t trained40m_w284_1h1t trained40m_w1_10h100t
  revdisc_w284_10h100t revdisc_w284_1h1t revdisc_w1_10h100t disc_w284_10h100t revbox_w284_10h100t
  revdisc_trained40m_w284_10h100t revdisc_trained40m_w284_1h1t holonomic_10h100t_heldout revdisc_w284_10h100t_heldout
  best_w284_10h100t_heldout headingobs40m_w284_10h100t headingobs40m_w284_1h1t
  headingobs40m_l01_w284_10h100t headingobs40m_l01_w284_1h1t)
for name in "${@:-${ORDER[@]}}"; do
  while [ -e /tmp/shepherd_quiet ]; do sleep 30; done
  echo "== $name: scripts/evaluate ${RUNS[$name]} --out experiments/unicycle/records/$name"
  # shellcheck disable=SC2086
  nice -n 19 scripts/evaluate ${RUNS[$name]} --out "experiments/unicycle/records/$name"
done
