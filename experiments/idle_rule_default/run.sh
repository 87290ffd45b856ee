#!/usr/bin/env bash
# experiments/idle_rule_default: which idle rule is the default (issue 38, item 6). Every run is
# one scripts/evaluate command on held-out seeds (7000.., not used to choose any rule's settings),
# the rules side by side on the same seeds and machine. Raw records go to raw/<name>/ (gitignored);
# the committed copy is records/<name>/{summary.md,results.json.gz}; table.py renders README's table.
# Usage: experiments/idle_rule_default/run.sh [name ...]   (default: all, in ORDER; a run whose
# records/<name>/results.json.gz exists is skipped). nice -n 5, --workers 2 (shared 2-core machine).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
HERE=experiments/idle_rule_default
C3=(--herders 10 --targets 100 --obstacles 3 --no-progress --workers 2)
declare -A RUNS=()
for r in follow contain goal_rim; do
  RUNS[ppo_$r]="${C3[*]} --seed 7000 --episodes 500 --controller policy --idle-behavior $r"
  RUNS[vortex_$r]="${C3[*]} --seed 7000 --episodes 200 --controller vortex --idle-behavior $r"
done
# search is contain with unlimited sensing (shepherd_core/idle_rules.py:search); checked on 100 seeds
RUNS[ppo_search]="${C3[*]} --seed 7000 --episodes 100 --controller policy --idle-behavior search"
for r in follow contain search; do
  RUNS[hold_$r]="${C3[*]} --seed 7000 --episodes 50 --controller policy --idle-behavior $r --hold-s 60 --chunk 4"
  RUNS[xi5_$r]="${C3[*]} --seed 7000 --episodes 100 --controller policy --idle-behavior $r --sensing-radius 5"
  RUNS[xi2.5_$r]="${C3[*]} --seed 7000 --episodes 100 --controller policy --idle-behavior $r --sensing-radius 2.5"
  RUNS[c0_$r]="--herders 10 --targets 100 --obstacles 0 --no-progress --workers 2 --seed 7000 --episodes 200 --controller policy --idle-behavior $r"
  RUNS[20h_$r]="--herders 20 --targets 200 --obstacles 3 --no-progress --workers 2 --seed 7000 --episodes 100 --controller policy --idle-behavior $r --chunk 4"
  RUNS[50h_$r]="--herders 50 --targets 500 --obstacles 3 --no-progress --workers 2 --seed 7000 --episodes 100 --controller policy --idle-behavior $r --chunk 2"
  RUNS[holdxi5_$r]="${C3[*]} --seed 7000 --episodes 50 --controller policy --idle-behavior $r --hold-s 60 --chunk 4 --sensing-radius 5"
  RUNS[vortexxi5_$r]="${C3[*]} --seed 7000 --episodes 100 --controller vortex --idle-behavior $r --sensing-radius 5"
  RUNS[kill3_$r]="${C3[*]} --seed 7000 --episodes 100 --controller policy --idle-behavior $r --kill 3"
done
ORDER=(ppo_follow ppo_contain vortex_follow vortex_contain ppo_search hold_follow hold_contain
  xi5_follow xi5_contain xi5_search xi2.5_follow xi2.5_contain xi2.5_search
  20h_follow 20h_contain c0_follow c0_contain kill3_follow kill3_contain 50h_follow 50h_contain ppo_goal_rim vortex_goal_rim
  holdxi5_follow holdxi5_search vortexxi5_follow vortexxi5_search)
for name in "${@:-${ORDER[@]}}"; do
  [[ -n ${RUNS[$name]:-} ]] || { echo "run.sh: unknown run $name" >&2; exit 2; }
  [[ -f $HERE/records/$name/results.json.gz ]] && continue
  echo "== $(date -u +%H:%M:%S) $name: scripts/evaluate ${RUNS[$name]} --out $HERE/raw/$name"
  # shellcheck disable=SC2086
  nice -n 5 scripts/evaluate ${RUNS[$name]} --out "$HERE/raw/$name"
  mkdir -p "$HERE/records/$name"
  cp "$HERE/raw/$name/summary.md" "$HERE/records/$name/"
  gzip -9 -n -c "$HERE/raw/$name/results.json" >"$HERE/records/$name/results.json.gz"
done
