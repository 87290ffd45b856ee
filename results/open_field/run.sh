#!/usr/bin/env bash
# results/open_field: open fields (C = 0 obstacles), issue 24 item 4 (docs/results.md, "Open fields").
#   results/open_field/run.sh [evaluate|summary|map_sincro|map_ours|map_sincro_contain|map_sincro_herding|plot]...   (default: all, in order)
# evaluate:   5H-50T, 10H-100T at C = 0, E = 200 (seeds 0..199) in pieces of 20 seeds, both
#             controllers, default idle rule (follow), episode cap episode_steps_multi = 30000 steps.
#             2H-5T (2h5t_c0/results.json, both controllers, one run) was made by this stage's first
#             version: scripts/evaluate --herders 2 --targets 5 --obstacles 0 --episodes 200 --seed 0
#             --controller both --no-progress --out results/open_field/2h5t_c0. WORKERS: --workers (default 1).
# summary:    the pieces' records pooled per cell and controller (summary.md).
# map_sincro: the herdability map in the SINCRO group's setting (config/sincro_open_field.yaml),
# map_ours:   and in our physics (config/shepherd.yaml); E = 20 per cell, both controllers; the
#             sqrt(M) subset and the caps are set below (the full 2..25 grid did not fit the budget).
# map_sincro_contain: the SINCRO-setting map again with the contain idle rule (D = 1 empties an
#             unfenced goal within seconds), roots ROOTS_CONTAIN.
# map_sincro_herding: again with config/sincro_herding.yaml (contain, its fence retuned to D = 1).
# plot:       heatmaps (PNG) and tables (Markdown) of both maps.
# Resumable: the maps skip the cells they hold; the evaluations rerun. CONTROLLERS="policy" (or
# "vortex") runs one controller's map, CELLS="10:100" (N:M) some of the evaluations: several shells
# run parts at once.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
OUT=results/open_field
ROOTS_SINCRO=${ROOTS_SINCRO:-2,4,7,10,13,16,20,25}
ROOTS_OURS=${ROOTS_OURS:-2,4,7,10,13,16,20,25}
ROOTS_CONTAIN=${ROOTS_CONTAIN:-2,4,7,10,13,16,20,25}
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(evaluate summary map_sincro map_ours map_sincro_contain map_sincro_herding plot)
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
    map_sincro|map_ours|map_sincro_contain|map_sincro_herding)
      case "$stage" in
        map_sincro) args=(--params config/sincro_open_field.yaml --roots "$ROOTS_SINCRO") ;;
        map_ours) args=(--roots "$ROOTS_OURS" --max-steps 30000) ;;
        map_sincro_contain)
          args=(--params config/sincro_open_field.yaml --roots "$ROOTS_CONTAIN" --idle-behavior contain) ;;
        map_sincro_herding)
          args=(--params config/sincro_open_field.yaml --roots "$ROOTS_CONTAIN" --herding config/sincro_herding.yaml) ;;
      esac
      for controller in ${CONTROLLERS:-policy vortex}; do
        scripts/_module shepherd_core.evaluation.herdability --controller "$controller" "${args[@]}" \
          --episodes 20 --batch 4 --out "$OUT/${stage#map_}"
      done ;;
    plot)
      dirs=("$OUT/sincro" "$OUT/ours")
      for extra in sincro_contain sincro_herding; do [ -d "$OUT/$extra" ] && dirs+=("$OUT/$extra"); done
      scripts/_module shepherd_core.evaluation.herdability_plot "${dirs[@]}" --out "$OUT" ;;
    *) echo "run.sh: unknown stage '$stage' (evaluate, summary, map_sincro, map_ours, map_sincro_contain, map_sincro_herding, plot)" >&2; exit 2 ;;
  esac
done
