#!/usr/bin/env bash
# What unmodelled time offsets do to SRE, and whether --free nav_dt,right_dt finds them
# (docs/selfcal.md "Time offsets"). Sessions: the presets harbour-turn and s2-facade with one
# timing key added (bench/time_offsets/*.yaml), 60 pairs, seed 1; reference: the onshore session of
# seed 1. Prints each run's errors (bench/caldir_errors.py) and the estimated offsets.
#
#   bench/bench_time_offsets.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-build}"
WORK="${2:-$BUILD/bench/time-offsets}"
CLI="$(cd "$BUILD" && pwd)/bin/stereocal"
PY=/usr/bin/python3
[ -x "$CLI" ] || { echo "bench_time_offsets: $CLI not built" >&2; exit 2; }
mkdir -p "$WORK"
sim() {  # NAME SCENARIO_OR_PRESET -> WORK/NAME
  [ -f "$WORK/$1/session.yaml" ] && return 0
  case "$2" in
    *.yaml) "$CLI" simulate --scenario "$2" --seed 1 --frames 60 --out "$WORK/$1" --force --quiet ;;
    *) "$CLI" simulate --preset "$2" --seed 1 --frames 60 --out "$WORK/$1" --force --quiet ;;
  esac
}
sim onshore onshore
[ -f "$WORK/ref/calibration.json" ] || "$CLI" calibrate --session "$WORK/onshore" --out "$WORK/ref" --force --quiet
sim harbour-turn harbour-turn
sim s2-facade s2-facade
for f in "$here"/bench/time_offsets/*.yaml; do sim "$(basename "$f" .yaml)" "$f"; done
run() {  # RUN SESSION [selfcal options]
  local name="$1" s="$WORK/$2"
  shift 2
  # A right camera only stamped late needs a pairing tolerance beyond the default 2 ms.
  "$CLI" selfcal --session "$s" --init "$WORK/ref" --out "$WORK/runs/$name" --force \
    --pair-tolerance-ms 10 "$@" > "$WORK/runs/$name.log" 2>&1
  echo "== $name ($*)"
  $PY "$here/bench/caldir_errors.py" "$WORK/runs/$name" "$s/truth" | head -3
  $PY - "$WORK/runs/$name/calibration.json" <<'PYEOF'
import json, sys
j = json.load(open(sys.argv[1])); st = j["state"]
d = dict(zip(st["names"], zip(st["values"], st["sigma"])))
print("nav_dt %.1f +- %.1f ms, right_dt %.1f +- %.1f ms, accepted %s" % (
    1e3 * d["nav_dt"][0], 1e3 * d["nav_dt"][1], 1e3 * d["right_dt"][0], 1e3 * d["right_dt"][1],
    j["accepted"]))
PYEOF
}
mkdir -p "$WORK/runs"
run base harbour-turn
run rexp5-held harbour-turn-rexp5
run rexp5-free harbour-turn-rexp5 --free default,right_dt
run nav25-held harbour-turn-nav25
run nav25-free harbour-turn-nav25 --free default,nav_dt
run stamp5-both harbour-turn-right5 --free default,nav_dt,right_dt
run base-both harbour-turn --free default,nav_dt,right_dt
run s2-base s2-facade
run s2-rexp5-held s2-facade-rexp5
run s2-rexp5-free s2-facade-rexp5 --free default,right_dt
