#!/usr/bin/env bash
# results/open_field: open fields (C = 0 obstacles), issue 24 item 4 (docs/results.md, "Open fields").
#   results/open_field/run.sh [evaluate|summary|map_ours|map_walls|map_walls_paper_model|heldout_walls|reference|plot]...   (default: all, in order)
# evaluate:   5H-50T, 10H-100T at C = 0, E = 200 (seeds 0..199) in pieces of 20 seeds, both
#             controllers, default idle rule (follow), episode cap episode_steps_multi = 30000 steps.
#             2H-5T (2h5t_c0/results.json, both controllers, one run) was made by this stage's first
#             version: scripts/evaluate --herders 2 --targets 5 --obstacles 0 --episodes 200 --seed 0
#             --controller both --no-progress --out results/open_field/2h5t_c0. WORKERS: --workers (default 1).
# summary:    the pieces' records pooled per cell and controller (summary.md).
# map_ours:   the herdability map in our physics (config/shepherd.yaml); E = 20 per cell, both
#             controllers, cap 30000 steps.
# map_walls:  the map in the SINCRO group's setting (config/sincro_open_field.yaml: D = 1, dt 0.05,
#             walls at +-25, cap 100000 steps) with their criterion (--criterion sincro: mean peak
#             chi >= 0.99) and config/sincro_herding.yaml (press); the policy is the one trained in
#             that setting (models/driving_policy_sincro.pt, every sqrt(M) = 2..25: ROOTS_WALLS), and
#             the vortex heuristic (ROOTS_WALLS_OTHERS).
# map_walls_paper_model: the same with the committed policy trained in the paper's physics
#             (models/driving_policy.pt), policy only: what the training in their setting adds.
# heldout_walls: the policy's cells (N x sqrt(M), HELDOUT_CELLS) where it needs one herder fewer
#             than their PPO, rerun on seeds 20..49 (sincro_walls_heldout/).
# reference:  their own heuristic herder in their env's step (transcribed) and in our core with
#             config/sincro_open_field.yaml, on the cells of its boundary, and their step from our
#             initial density (sincro_reference/). Their map itself is read back from their figure by
#             sincro_reference/digitize.py (needs their repository; its output their_map.json is committed).
# plot:       heatmaps (PNG) and tables (Markdown) of the maps.
# The maps made before the walls (map_sincro, map_sincro_contain, map_sincro_herding): before_walls/.
# Resumable: the maps skip the cells they hold; the evaluations rerun. CONTROLLERS="policy" (or
# "vortex") runs one controller's map, CELLS="10:100" (N:M) some of the evaluations: several shells
# run parts at once.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
OUT=results/open_field
ROOTS_OURS=${ROOTS_OURS:-2,4,7,10,13,16,20,25}
ROOTS_WALLS=${ROOTS_WALLS:-2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,25}  # the policy: every sqrt(M)
ROOTS_WALLS_OTHERS=${ROOTS_WALLS_OTHERS:-2,4,7,10,13,16,20,25}  # the vortex and the paper model
WALLS=(--params config/sincro_open_field.yaml --herding config/sincro_herding.yaml --criterion sincro)
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(evaluate summary map_ours map_walls map_walls_paper_model heldout_walls reference plot)
for stage in "${stages[@]}"; do
  case "$stage" in
    evaluate)
      # In pieces of 20 seeds (resumable: a piece with a results.json is kept), round-robin over the cells.
      for first in $(seq 0 20 180); do
        for cell in ${CELLS:-5:50 10:100}; do
          n=${cell%%:*} m=${cell##*:}
          for controller in ${CONTROLLERS:-policy vortex}; do
            piece="$OUT/${n}h${m}t_c0/$controller/seeds_$first"
            [ -f "$piece/results.json" ] && continue
            scripts/evaluate --herders "$n" --targets "$m" --obstacles 0 --episodes 20 --seed "$first" \
              --controller "$controller" --workers "${WORKERS:-1}" --no-progress --out "$piece"
          done
        done
      done ;;
    summary)
      scripts/_module shepherd_core.evaluation.pieces "$OUT" --out "$OUT/summary.md" ;;
    map_ours)
      for controller in ${CONTROLLERS:-policy vortex}; do
        scripts/_module shepherd_core.studies.herdability --controller "$controller" --roots "$ROOTS_OURS" \
          --max-steps 30000 --episodes 20 --batch 4 --out "$OUT/ours"
      done ;;
    map_walls)
      for controller in ${CONTROLLERS:-policy vortex}; do
        roots=$ROOTS_WALLS_OTHERS; [ "$controller" = policy ] && roots=$ROOTS_WALLS
        scripts/_module shepherd_core.studies.herdability --controller "$controller" "${WALLS[@]}" --roots "$roots" \
          --model models/driving_policy_sincro.pt --episodes 20 --batch 4 --out "$OUT/sincro_walls"
      done ;;
    map_walls_paper_model)
      scripts/_module shepherd_core.studies.herdability --controller policy "${WALLS[@]}" \
        --roots "$ROOTS_WALLS_OTHERS" --episodes 20 --batch 4 --out "$OUT/sincro_walls_paper_model" ;;
    heldout_walls)
      # the policy's cells where it needs one herder fewer than their PPO, on 30 more seeds (20..49)
      for cell in ${HELDOUT_CELLS:-3x5 6x9 7x10 8x11 8x12 9x13 9x14 10x15 11x17 12x18 14x21 15x22 16x23}; do
        n=${cell%x*} root=${cell#*x}
        scripts/_module shepherd_core.studies.herdability --controller policy "${WALLS[@]}" --roots "$root" \
          --herders-min "$n" --herders-max "$n" --seed 20 --episodes 30 --batch 6 \
          --model models/driving_policy_sincro.pt --out "$OUT/sincro_walls_heldout/n${n}_sqrtm${root}"
      done ;;
    reference)
      for cells in ${REFERENCE_CELLS:-8x100,9x100}; do
        python results/open_field/sincro_reference/their_rule.py --cells "$cells" --seeds 0..3 \
          | tee "$OUT/sincro_reference/results_${cells//,/_}.txt"
      done
      # their step from our initial density (uniform in area): is the density what differs?
      python results/open_field/sincro_reference/their_rule.py --cells 8x100,9x100 --seeds 0..3 --which theirs \
        --density area | tee "$OUT/sincro_reference/results_8x100_9x100_theirs_area.txt" ;;
    plot)
      dirs=("$OUT/ours")
      for extra in sincro_walls sincro_walls_paper_model; do [ -d "$OUT/$extra" ] && dirs+=("$OUT/$extra"); done
      scripts/_module shepherd_core.studies.herdability_plot "${dirs[@]}" --out "$OUT" ;;
    *) echo "run.sh: unknown stage '$stage' (evaluate, summary, map_ours, map_walls, map_walls_paper_model, heldout_walls, reference, plot)" >&2; exit 2 ;;
  esac
done
