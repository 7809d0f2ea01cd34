#!/usr/bin/env bash
# Stereo depth against the LiDAR on a KITTI raw drive (docs/real-data.md "Depth against LiDAR"):
# the drive's own rectified calibration (P_rect_00 / P_rect_01 of calib_cam_to_cam.txt: pinhole,
# R = I) as a CALDIR through `stereocal convert`, `stereocal eval` on the session, then on the
# session perturbed by a known right-camera yaw (`stereocal perturb`, default 0.05 deg). Prints
# per run the fit (s - 1, delta, yaw error) and the LiDAR disparity metrics, and the change the
# perturbation made: the yaw error should move by -YAW, s by less than 0.1 %.
#
#   bench/bench_lidar_eval.sh DRIVE_SESSION [CALIB_CAM_TO_CAM] [BUILD_DIR] [WORK_DIR]
#
# DRIVE_SESSION: a session with lidar0/ made from the drive's grey pair (image_00/01);
# CALIB_CAM_TO_CAM defaults to DRIVE_SESSION/calib_cam_to_cam.txt. Environment: YAW (deg, 0.05),
# FRAMES (0 = every pair).
set -euo pipefail
SESSION="${1:?usage: bench_lidar_eval.sh DRIVE_SESSION [CALIB_CAM_TO_CAM] [BUILD_DIR] [WORK_DIR]}"
CALIB="${2:-$SESSION/calib_cam_to_cam.txt}"
BUILD="${3:-build}"
WORK="${4:-/tmp/stereocal-bench-lidar}"
YAW="${YAW:-0.05}"
FRAMES="${FRAMES:-0}"
CLI="$(cd "$BUILD" && pwd)/bin/stereocal"
PY=/usr/bin/python3
[ -x "$CLI" ] || { echo "bench_lidar_eval: $CLI not built" >&2; exit 2; }
[ -d "$SESSION/lidar0" ] || { echo "bench_lidar_eval: $SESSION has no lidar0/" >&2; exit 2; }
[ -f "$CALIB" ] || { echo "bench_lidar_eval: $CALIB does not exist" >&2; exit 2; }
mkdir -p "$WORK"

# The rectified pair's calibration: K from P_rect_00 / P_rect_01, B = -P_rect_01[0,3] / fx.
"$PY" - "$CALIB" "$SESSION/session.yaml" "$WORK/kitti_rect.yml" <<'PYEOF'
import re, sys
calib, session, out = sys.argv[1:]
p = {}
for line in open(calib):
    key, _, values = line.partition(":")
    if key in ("P_rect_00", "P_rect_01"):
        p[key] = [float(v) for v in values.split()]
w, h = re.search(r"image_size:\s*\[(\d+),\s*(\d+)\]", open(session).read()).groups()
def mat(name, rows, cols, data):
    return (f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n"
            f"   data: [ {', '.join(repr(v) for v in data)} ]\n")
k = lambda q: [q[0], q[1], q[2], q[4], q[5], q[6], q[8], q[9], q[10]]
b = -p["P_rect_01"][3] / p["P_rect_01"][0]
open(out, "w").write("%YAML:1.0\n---\n" + f"image_size: [ {w}, {h} ]\n"
                     + mat("M1", 3, 3, k(p["P_rect_00"])) + mat("D1", 1, 4, [0.0] * 4)
                     + mat("M2", 3, 3, k(p["P_rect_01"])) + mat("D2", 1, 4, [0.0] * 4)
                     + mat("R", 3, 3, [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]) + mat("T", 3, 1, [-b, 0.0, 0.0])
                     + "lensmodel1: LENSMODEL_PINHOLE\nlensmodel2: LENSMODEL_PINHOLE\nT_unit: m\n")
PYEOF
"$CLI" convert --in "$WORK/kitti_rect.yml" --out "$WORK/kitti_cal" --force >/dev/null
"$CLI" perturb --session "$SESSION" --out "$WORK/perturbed" --cal "$WORK/kitti_cal" \
  --right-rotation-deg "0,0,$YAW" --force
# eval exits 3 on its rectification threshold (0.05 px, a simulator-level figure); the LiDAR
# figures are written either way.
for run in original perturbed; do
  s="$SESSION"; [ "$run" = perturbed ] && s="$WORK/perturbed"
  "$CLI" eval --session "$s" --cal kitti="$WORK/kitti_cal" --out "$WORK/eval_$run" \
    --frames "$FRAMES" --force 2>"$WORK/eval_$run.log" || [ $? = 3 ]
done
"$PY" - "$WORK" "$YAW" <<'PYEOF'
import json, sys
work, yaw = sys.argv[1], float(sys.argv[2])
fits = {}
print(f"{'run':<22} {'frames':>6} {'points':>8} {'D1 %':>6} {'bad1 %':>6} {'bad2 %':>6} {'bad3 %':>6} "
      f"{'avgerr':>6} {'s-1 %':>7} {'delta px':>8} {'yaw err deg':>11}")
for run in ("original", "perturbed"):
    cals = json.load(open(f"{work}/eval_{run}/summary.json"))["calibrations"]
    for name in sorted(cals):
        l, label = cals[name]["depth_vs_lidar"], f"{run}/{name}"
        d, f = l["disparity"], l["fit"]
        fits[label] = f
        print(f"{label:<22} {l['frames']:>6} {l['points']:>8} {d['d1_pct']:>6.2f} {d['bad1_pct']:>6.2f} "
              f"{d['bad2_pct']:>6.2f} {d['bad3_pct']:>6.2f} {d['avgerr_px']:>6.3f} "
              f"{f['depth_scale_error_pct']:>+7.3f} {f['delta_px']:>+8.3f} {f['yaw_error_deg']:>+11.4f}")
a, b = fits["original/kitti"], fits["perturbed/kitti"]
print(f"perturbed by yaw {yaw} deg, same calibration: yaw error moved "
      f"{b['yaw_error_deg'] - a['yaw_error_deg']:+.4f} deg (expected {-yaw:+.4f}), s - 1 moved "
      f"{b['depth_scale_error_pct'] - a['depth_scale_error_pct']:+.3f} %")
t = fits.get("perturbed/truth")
if t:
    print(f"perturbed session with its truth/ (the changed calibration): yaw error {t['yaw_error_deg']:+.4f} deg "
          f"(original {a['yaw_error_deg']:+.4f}), s - 1 {t['depth_scale_error_pct']:+.3f} %")
PYEOF
