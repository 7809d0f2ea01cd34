#!/usr/bin/env bash
# Accuracy of stereocal selfcal against the simulator's truth: the self-calibration targets of docs/selfcal.md.
#
#   bench/bench_selfcal_accuracy.sh [BUILD_DIR] [WORK_DIR] [--ablation] [--frames N]
#
# 1. `onshore` preset -> `stereocal calibrate` -> REF (the onshore reference, with its covariance);
# 2. `s2-facade` and `s1-apriltags` presets (the sea rig differs from the onshore one: scenarios/);
# 3. selfcal --init REF on each with the defaults, and on s2-facade again with 20 % of the triplets
#    and stereo matches replaced by outliers (--inject-outliers 0.2);
# 4. every CALDIR (REF too) against the session's truth with bench/caldir_errors.py (mrcal's Python
#    API), then a PASS/FAIL line per run against the self-calibration targets.
# --ablation adds the thesis-like variants of docs/ablation.md on both presets.
# Sessions and REF are kept in WORK_DIR and reused; selfcal is rerun every time.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
BUILD=build
WORK=""
ABLATION=0
FRAMES=0
pos=0
while [ $# -gt 0 ]; do
  case "$1" in
    --ablation) ABLATION=1 ;;
    --frames) FRAMES="$2"; shift ;;
    *) if [ $pos -eq 0 ]; then BUILD="$1"; else WORK="$1"; fi; pos=$((pos + 1)) ;;
  esac
  shift
done
WORK="${WORK:-$BUILD/bench/selfcal-accuracy}"
CLI="$BUILD/bin/stereocal"
PY=/usr/bin/python3
ERR="$PY $here/bench/caldir_errors.py"
[ -x "$CLI" ] || { echo "bench_selfcal_accuracy: $CLI not built" >&2; exit 2; }
mkdir -p "$WORK"
for p in onshore s2-facade s1-apriltags; do
  [ -f "$WORK/$p/session.yaml" ] || "$CLI" simulate --preset "$p" --out "$WORK/$p" --force --quiet
done
[ -f "$WORK/ref/calibration.json" ] ||
  "$CLI" calibrate --session "$WORK/onshore" --out "$WORK/ref" --force --quiet
echo "cores: $(nproc), load: $(cut -d' ' -f1-3 /proc/loadavg), frames: ${FRAMES} (0 = all)"

# run NAME PRESET [selfcal options...]: selfcal, then the errors, then the verdict.
run() {
  local name="$1" preset="$2"
  shift 2
  local out="$WORK/out-$name"
  local t0=$(date +%s.%N)
  "$CLI" selfcal --session "$WORK/$preset" --init "$WORK/ref" --out "$out" --frames "$FRAMES" \
    --force "$@" > /dev/null
  local t1=$(date +%s.%N)
  echo "== $name ($preset: selfcal $*) $(printf '%.1f' "$(echo "$t1 - $t0" | bc)") s wall"
  $ERR "$out" "$WORK/$preset/truth" --label "  " --json "$out/errors.json"
  $PY - "$out" "$preset" <<'EOF'
import json, sys
out, preset = sys.argv[1:3]
e = json.load(open(f"{out}/errors.json")); j = json.load(open(f"{out}/calibration.json"))
r, c = e["rig"], e["cameras"]
t = j["timings_s"]
checks = [("yaw <= 0.01 deg", abs(r["yaw_err_deg"]) <= 0.01),
          ("roll, pitch <= 0.02 deg", max(abs(r["roll_err_deg"]), abs(r["pitch_err_deg"])) <= 0.02),
          ("fx, fy <= 0.2 %", max(abs(c[k][f]) for k in c for f in ("fx_err_pct", "fy_err_pct")) <= 0.2),
          ("cx, cy <= 3 px", max(abs(c[k][f]) for k in c for f in ("cx_err_px", "cy_err_px")) <= 3),
          ("median proj. diff <= 0.3 px", max(c[k]["proj_diff_median_px"] for k in c) <= 0.3)]
if preset == "s1-apriltags":
    checks = [("every parameter within 3 sigma", max(map(abs, e["nsigma"].values())) <= 3)]
n = j["triplets"]
print(f"  timings: features {t['features']:.1f} s, matching {t['matching']:.1f} s, solve {t['solve']:.1f} s;"
      f" triplets used sre1 {n['sre1']['used']} sre2 {n['sre2']['used']}, coplanarity {n['coplanarity']['used']}")
ep = j["residuals"]["epipolar_px"]
print(f"  epipolar distances of the used triplets: stereo median {ep['stereo_median']:.2f} px, 99 % "
      f"{ep['stereo_p99']:.2f}; temporal median {ep['temporal_median']:.2f}, 99 % {ep['temporal_p99']:.2f}")
inj = j["options"].get("injected_outliers")
if inj:
    print(f"  injected outliers: {inj['triplets']} triplets, {inj['stereo_matches']} stereo matches")
for w in j["observability"]["weakest"][:3]:
    print(f"  weakly observed: {w['summary']}")
fails = [n for n, ok in checks if not ok]
print("  " + ("PASS" if not fails else "FAIL: " + "; ".join(fails)) + " (" + ", ".join(n for n, _ in checks) + ")")
EOF
}

echo "== reference (onshore calibration) against the s2-facade sea rig"
$ERR "$WORK/ref" "$WORK/s2-facade/truth" --label "  "
run s2-default s2-facade
run s2-outliers20 s2-facade --inject-outliers 0.2
run s1-default s1-apriltags
if [ "$ABLATION" = 1 ]; then
  for preset in s2-facade s1-apriltags; do
    short=${preset%%-*}
    run "$short-no-ransac" "$preset" --no-ransac
    run "$short-no-prior" "$preset" --prior none
    run "$short-no-whitening" "$preset" --no-whitening
    run "$short-thesis-like" "$preset" --no-ransac --prior none --no-whitening --temporal-gap 1
  done
fi
