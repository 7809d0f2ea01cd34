#!/usr/bin/env bash
# The campaign script from a fresh clone: bench/bench_selfcal_methods.sh on one short preset and
# seed, with nothing made beforehand (it simulates and calibrates what it needs). Passes when both
# self-calibrations and the reference have a row with numeric rotation errors in its table.
#   tests/bench/methods_smoke.sh BUILD_DIR
set -euo pipefail
build="$1"
here="$(cd "$(dirname "$0")/../.." && pwd)"
work="$(mktemp -d "${TMPDIR:-/tmp}/stereocal-methods-smoke.XXXXXX")"
trap 'rm -rf "$work"' EXIT
bash "$here/bench/bench_selfcal_methods.sh" "$build" "$work" --sim-frames 12 --frames 12 \
  --eval-frames 2 --presets harbour-turn --seeds 1 > "$work/out.txt" 2>&1 ||
  { cat "$work/out.txt"; echo "methods_smoke: the script exited $?" >&2; exit 1; }
fail=0
for m in reference sre epipolar; do
  # run, method, then yaw / pitch / roll as signed decimals.
  if ! grep -Eq "^harbour-turn-seed1 +$m +[+-][0-9.]+ +[+-][0-9.]+ +[+-][0-9.]+ " "$work/table.txt"; then
    echo "methods_smoke: no $m row with rotation errors in table.txt" >&2; fail=1
  fi
done
pairs="$(grep -vc '^#' "$work/sessions/harbour-turn-seed1/cam0/data.csv")"
[ "$pairs" = 12 ] || { echo "methods_smoke: the session has $pairs frames, not 12" >&2; fail=1; }
[ $fail -eq 0 ] || { cat "$work/out.txt"; exit 1; }
echo "methods_smoke: table.txt has the reference, sre and epipolar rows"
