#!/usr/bin/env bash
# The commands behind results/fleet_speed.md, results/step_breakdown.md and results/agreement_100h (from the
# repository root: bench/fleet_speed.sh; never in CI). "old" is 0b4fb0b, the last revision with one
# state subscription and one TwistStamped per herder node, in a worktree of its own; old and new
# alternate configuration by configuration so that load changes hit both alike. The 100H-1000T
# realtime and 50H-1000T recorder rows are run for the new tree only.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
case "${1:-}" in -h | --help) sed -n '2,6p' "$0" | cut -c3-; exit 0 ;; esac
source scripts/env.sh
old=${OLD_TREE:-/tmp/shepherd_old}
if [ ! -d "$old" ]; then
  git worktree add --detach "$old" 0b4fb0b
  ln -s "$PWD/.venv" "$old/.venv"
  (cd "$old" && scripts/setup)
fi
for cfg in 10h_lockstep 10h_main_job 10h_realtime 10h_realtime_burners 100h_lockstep; do
  python bench/fleet_speed.py --tree "$old" --label old --out results/fleet_speed/old.json --only "$cfg"
  python bench/fleet_speed.py --tree . --label new --out results/fleet_speed/new.json --only "$cfg"
done
python bench/fleet_speed.py --tree . --label new --out results/fleet_speed/new.json --only 100h_realtime,50h_recorder
python bench/fleet_speed.py --report results/fleet_speed/old.json results/fleet_speed/new.json
nice -n 10 python bench/step_breakdown.py --repeats 7
python -m shepherd_bringup.agreement --herders 100 --targets 1000 --obstacles 3 --episodes 1 --max-steps 300 --idle-behavior follow \
    --out results/agreement_100h
