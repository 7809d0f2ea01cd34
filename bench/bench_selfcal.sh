#!/usr/bin/env bash
# Speed of stereocal selfcal: features + matching with SIFT and ORB, and the solve, on a
# simulated s1-apriltags session (126 stereo pairs). Prints the per-stage timings that
# calibration.json records. Run on an otherwise idle 2-core machine for the figure.
#   bench/bench_selfcal.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
BUILD=${1:-build}
WORK=${2:-$BUILD/bench/selfcal}
CLI="$BUILD/bin/stereocal"
mkdir -p "$WORK"
[ -d "$WORK/s1" ] || "$CLI" simulate --preset s1-apriltags --out "$WORK/s1" --quiet
# Initial calibration: the onshore reference if given in REF (REF from
# `stereocal calibrate --session ONSHORE --out REF` on `stereocal simulate --preset onshore`), else
# the session's truth rig (the solve converges in fewer iterations from it).
INIT=${REF:-$WORK/s1/truth}
for feat in sift orb; do
  "$CLI" selfcal --session "$WORK/s1" --init "$INIT" --out "$WORK/out-$feat" --features "$feat" \
    --threads 2 --force --json > "$WORK/out-$feat.json"
  /usr/bin/python3 - "$WORK/out-$feat.json" "$feat" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); t = j["timings_s"]; n = j["triplets"]
print("selfcal s1-apriltags %-5s pairs %d  features+matching %.1f s (features %.1f, matching %.1f)  solve %.1f s  "
      "triplets sre1 %d sre2 %d" % (sys.argv[2], j["options"]["pairs_used"], t["features"] + t["matching"], t["features"],
                                    t["matching"], t["solve"], n["sre1"]["used"], n["sre2"]["used"]))
PY
done
