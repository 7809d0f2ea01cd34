#!/usr/bin/env bash
# Reference calibration on the simulated `onshore` preset: detection + solve time (the figure:
# <= 30 s on 2 cores for 40 pairs at 1224x1024) and the errors against the simulator's truth.
#
#   bench/bench_calibrate.sh [BUILD_DIR] [WORK_DIR] [extra calibrate options...]
#   e.g. bench/bench_calibrate.sh build /tmp/bench-cal --backend opencv
#
# The session is simulated once (kept in WORK_DIR/onshore); the calibration is redone each run.
# SEED=N simulates with another seed (use another WORK_DIR per seed), e.g.
#   SEED=2 bench/bench_calibrate.sh build /tmp/bench-cal-seed2
#   bench/bench_calibrate.sh build /tmp/bench-cal --refine cornersubpix   # without the saddle fit
set -euo pipefail
BUILD=${1:-build}
WORK=${2:-$BUILD/bench/calibrate}
shift 2 2>/dev/null || shift $# 2>/dev/null || true
CLI="$BUILD/bin/stereocal"
PY=/usr/bin/python3
mkdir -p "$WORK"
if [ ! -f "$WORK/onshore/session.yaml" ]; then
  echo "simulating the onshore preset into $WORK/onshore (once)" >&2
  "$CLI" simulate --preset onshore --seed "${SEED:-1}" --out "$WORK/onshore" --force --quiet
fi
echo "cores: $(nproc), load: $(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s.%N)
/usr/bin/time -f "calibrate: %e s wall, %U s user, %S s sys" \
  "$CLI" calibrate --session "$WORK/onshore" --out "$WORK/cal" --force --quiet --json "$@" \
  > "$WORK/calibrate.json"
end=$(date +%s.%N)
"$PY" - "$WORK/calibrate.json" <<'EOF'
import sys, json
j = json.load(open(sys.argv[1]))
t = j["timings_s"]
print("timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in t.items()))
print(f"detection + solve: {t['total']:.2f} s (figure: <= 30 s on 2 cores)")
r = j["residuals"]
print(f"images used {j['images']['used']}/{j['images']['total']}, RMS {r['rms_px']:.4f} px per corner "
      f"({r['rms_per_coordinate_px']:.4f} per coordinate), outliers {r['outliers']}, detector: {j['detector']}")
EOF
# Errors against the truth (mrcal's Python API). Figures: focal <= 0.05 %, principal point
# <= 0.5 px, median projection difference <= 0.05 px, relative rotation <= 0.005 deg, baseline
# <= 2 mm.
"$PY" "$(dirname "$0")/caldir_errors.py" "$WORK/cal" "$WORK/onshore/truth"
# The detected corners against their true projections.
"$PY" "$(dirname "$0")/corner_errors.py" "$WORK/onshore" "$WORK/cal"
