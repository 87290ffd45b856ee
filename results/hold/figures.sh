#!/usr/bin/env bash
# results/hold figures: Fig. 4 with chi(t) past t_g (a 60 s hold) for seed 0 of 10H-100T C=3 under
# the follow rule (today's) and the contain rule, and an animation of the contain episode.
# Usage: results/hold/figures.sh   (from anywhere; nice 19)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
for rule in follow contain; do
  extra=()
  [[ $rule == contain ]] && extra=(--animate --size 320 --max-frames 120 --gif-colors 32)
  nice -n 19 scripts/plot_episode --herders 10 --targets 100 --obstacles 3 --seed 0 --idle-behavior $rule \
    --hold-s 60 --out results/hold/fig4_${rule}_seed0.png "${extra[@]}"
done
