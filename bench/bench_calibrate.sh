#!/usr/bin/env bash
# Reference calibration on the simulated `onshore` preset: detection + solve time (the figure:
# <= 30 s on 2 cores for 40 pairs at 1224x1024) and the errors against the simulator's truth.
#
#   bench/bench_calibrate.sh [BUILD_DIR] [WORK_DIR] [extra calibrate options...]
#   e.g. bench/bench_calibrate.sh build /tmp/bench-cal --backend opencv
#
# The session is simulated once (kept in WORK_DIR/onshore); the calibration is redone each run.
set -euo pipefail
BUILD=${1:-build}
WORK=${2:-/tmp/stereocal-bench-calibrate}
shift 2 2>/dev/null || shift $# 2>/dev/null || true
CLI="$BUILD/bin/stereocal"
PY=/usr/bin/python3
mkdir -p "$WORK"
if [ ! -f "$WORK/onshore/session.yaml" ]; then
  echo "simulating the onshore preset into $WORK/onshore (once)" >&2
  "$CLI" simulate --preset onshore --out "$WORK/onshore" --force --quiet
fi
echo "cores: $(nproc), load: $(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s.%N)
/usr/bin/time -f "calibrate: %e s wall, %U s user, %S s sys" \
  "$CLI" calibrate --session "$WORK/onshore" --out "$WORK/cal" --force --quiet --json "$@" \
  > "$WORK/calibrate.json"
end=$(date +%s.%N)
"$PY" - "$WORK/cal" "$WORK/onshore/truth" "$WORK/calibrate.json" <<'EOF'
import sys, json, numpy as np, mrcal
caldir, truthdir, summary = sys.argv[1:4]
j = json.load(open(summary))
t = j["timings_s"]
print("timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in t.items()))
print(f"detection + solve: {t['total']:.2f} s (figure: <= 30 s on 2 cores)")
r = j["residuals"]
print(f"images used {j['images']['used']}/{j['images']['total']}, RMS {r['rms_px']:.4f} px per corner "
      f"({r['rms_per_coordinate_px']:.4f} per coordinate), outliers {r['outliers']}")
est = [mrcal.cameramodel(f"{caldir}/left.cameramodel"), mrcal.cameramodel(f"{caldir}/right.cameramodel")]
tru = [mrcal.cameramodel(f"{truthdir}/left.cameramodel"), mrcal.cameramodel(f"{truthdir}/right.cameramodel")]
for name, e, tr in zip(("left", "right"), est, tru):
    ie, it = e.intrinsics()[1], tr.intrinsics()[1]
    diff = mrcal.projection_diff((e, tr), gridn_width=60, use_uncertainties=False)[0]
    print(f"{name}: fx err {100*abs(ie[0]/it[0]-1):.4f} %, fy err {100*abs(ie[1]/it[1]-1):.4f} % (<= 0.05 %), "
          f"principal point err {np.hypot(ie[2]-it[2], ie[3]-it[3]):.3f} px (<= 0.5), "
          f"median projection diff {np.median(diff):.4f} px (<= 0.05), max {np.max(diff):.3f} px")
Re = mrcal.compose_Rt(est[1].extrinsics_Rt_fromref(), est[0].extrinsics_Rt_toref())
Rt = mrcal.compose_Rt(tru[1].extrinsics_Rt_fromref(), tru[0].extrinsics_Rt_toref())
dR = Re[:3] @ Rt[:3].T
ang = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
s = j["state"]
print(f"relative rotation err {ang:.5f} deg (<= 0.005), baseline err "
      f"{1000*abs(np.linalg.norm(Re[3]) - np.linalg.norm(Rt[3])):.3f} mm (<= 2), translation err "
      f"{1000*np.linalg.norm(Re[3]-Rt[3]):.3f} mm")
EOF
