#!/usr/bin/env bash
# Runs screen.sh for every line of a list file, two at a time (one per core of a 2-core machine).
#   experiments/training/screen_batch.sh LIST
# Each line of LIST: NAME SEED [EXTRA TRAINER FLAGS...]; the results collect in runs/screen/summary.tsv.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
while read -r line; do
  [ -z "$line" ] && continue
  case "$line" in \#*) continue ;; esac
  while [ "$(jobs -rp | wc -l)" -ge 2 ]; do wait -n; done
  # shellcheck disable=SC2086
  nice -n 10 "$here/screen.sh" $line &
done < "$1"
wait
