#!/usr/bin/env bash
# The two self-calibrations side by side: SRE (scale restraints + navigation) and epipolar
# (stereo coplanarity only), on every sea preset and 3 seeds, each with the onshore reference
# calibrated from its own seed as --init.
#
#   bench/bench_selfcal_methods.sh [BUILD_DIR] [WORK_DIR] [--frames N] [--eval-frames N]
#                                  [--presets "a b"] [--seeds "1 2 3"] [--campaign DIR]
#                                  [--sre-args "..."] [--epipolar-args "..."] [--sim-frames N]
#                                  [--sim-args "..."]
#
# --sim-frames N: sessions simulated here (sea and onshore) get N stereo pairs instead of the
# preset's length (a short smoke run; tests/bench runs it so).
#
# --eval-frames 0: no stereocal eval (the |dy| and depth-bias columns stay "-"): the error,
# coverage and acceptance columns come from the calibrations alone, for a loaded machine.
#
# --sim-args: extra simulate options for the sea sessions simulated here (e.g.
# "--realistic-errors", docs/scenario-format.md "Real-data errors"); the onshore references get
# none of them.
#
# --sre-args / --epipolar-args: extra selfcal options for one method (e.g. "--detect-scale 1
# --refine-window 0" for the sweep of docs/selfcal.md "Sub-pixel refinement"); use a WORK_DIR of
# its own per setting, since runs already there are kept.
#
# Sessions and references come from DIR/sessions/<preset>-seed<N> and DIR/ref/onshore-seed<N>
# (--campaign DIR, none by default) when they exist, else they are simulated / calibrated into
# WORK_DIR (default BUILD_DIR/bench/selfcal-methods).
# Per run: relative yaw / pitch / roll error and right/left focal ratio error against the truth
# (bench/caldir_errors.py, mrcal's Python API), rectification median |dy| and target depth bias
# against the true hull per range bin (stereocal eval, with the truth's own figures beside them),
# max |error| / sigma over the free parameters (coverage), accepted or not, and the wall time of
# the selfcal. One table at the end (WORK_DIR/table.txt), and one of SRE against the
# self-calibration targets per camera (fx/fy and projection difference against the reference's),
# then the epipolar targets (yaw <= 0.01 deg, roll/pitch <= 0.02 deg, |dy| within 0.01 px of the
# truth's, every parameter within 3 sigma, >= 3x faster than SRE on the same session). Runs already in WORK_DIR/runs are kept.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
BUILD=build
WORK=""
CAMPAIGN=""
FRAMES=0
EVAL_FRAMES=4
PRESETS="s1-apriltags s2-facade harbour-turn traffic-approach traffic-crossing traffic-overtaken joyride"
SEEDS="1 2 3"
SRE_ARGS=""
EPIPOLAR_ARGS=""
SIM_FRAMES=0
SIM_ARGS=""
pos=0
while [ $# -gt 0 ]; do
  case "$1" in
    --frames) FRAMES="$2"; shift ;;
    --eval-frames) EVAL_FRAMES="$2"; shift ;;
    --presets) PRESETS="$2"; shift ;;
    --seeds) SEEDS="$2"; shift ;;
    --campaign) CAMPAIGN="$2"; shift ;;
    --sre-args) SRE_ARGS="$2"; shift ;;
    --epipolar-args) EPIPOLAR_ARGS="$2"; shift ;;
    --sim-frames) SIM_FRAMES="$2"; shift ;;
    --sim-args) SIM_ARGS="$2"; shift ;;
    *) if [ $pos -eq 0 ]; then BUILD="$1"; else WORK="$1"; fi; pos=$((pos + 1)) ;;
  esac
  shift
done
CLI="$(cd "$BUILD" && pwd)/bin/stereocal"
PY=/usr/bin/python3
[ -x "$CLI" ] || { echo "bench_selfcal_methods: $CLI not built" >&2; exit 2; }
WORK="${WORK:-$BUILD/bench/selfcal-methods}"
mkdir -p "$WORK"
echo "cores: $(nproc), load: $(cut -d' ' -f1-3 /proc/loadavg), frames: $FRAMES (0 = all), eval frames: $EVAL_FRAMES"

session_dir() {  # PRESET SEED -> path (simulated into WORK when the campaign lacks it)
  local d="$CAMPAIGN/sessions/$1-seed$2"
  [ -n "$CAMPAIGN" ] || d="$WORK/sessions/$1-seed$2"
  while [ -d "$d.tmp" ]; do sleep 30; done  # the campaign is making it: wait, do not duplicate
  if [ ! -f "$d/session.yaml" ]; then
    d="$WORK/sessions/$1-seed$2"
    # shellcheck disable=SC2046,SC2086  # options, split on purpose
    [ -f "$d/session.yaml" ] || "$CLI" simulate --preset "$1" --seed "$2" --out "$d" --force --quiet \
      $([ "$SIM_FRAMES" -gt 0 ] && echo "--frames $SIM_FRAMES") $([ "$1" != onshore ] && echo "$SIM_ARGS") >&2
  fi
  echo "$d"
}
ref_dir() {  # SEED -> onshore reference of that seed
  local d="$CAMPAIGN/ref/onshore-seed$1"
  [ -n "$CAMPAIGN" ] || d="$WORK/ref/onshore-seed$1"
  while [ -d "$d.tmp" ]; do sleep 30; done
  if [ ! -f "$d/calibration.json" ]; then
    d="$WORK/ref/onshore-seed$1"
    [ -f "$d/calibration.json" ] ||
      "$CLI" calibrate --session "$(session_dir onshore "$1")" --out "$d" --force --quiet >&2
  fi
  echo "$d"
}

for seed in $SEEDS; do
  for preset in $PRESETS; do
    S="$(session_dir "$preset" "$seed")"
    REF="$(ref_dir "$seed")"
    R="$WORK/runs/$preset-seed$seed"
    mkdir -p "$R"
    for method in sre epipolar; do
      # Kept from an earlier run of the same WORK_DIR (delete runs/ to redo).
      [ -f "$R/$method.wall_s" ] && [ -f "$R/$method.errors.json" ] && continue
      t0=$(date +%s.%N)
      extra=$SRE_ARGS
      [ "$method" = epipolar ] && extra=$EPIPOLAR_ARGS
      # shellcheck disable=SC2086  # extra: several options, split on purpose
      if "$CLI" selfcal --method "$method" --session "$S" --init "$REF" --out "$R/$method" \
        --frames "$FRAMES" --force $extra > "$R/$method.log" 2>&1; then
        echo "$(echo "$(date +%s.%N) - $t0" | bc)" > "$R/$method.wall_s"
        $PY "$here/bench/caldir_errors.py" "$R/$method" "$S/truth" --json "$R/$method.errors.json" > /dev/null
      else
        echo "== $preset seed $seed $method: selfcal failed (exit $?), see $R/$method.log"
        rm -f "$R/$method.wall_s"
      fi
    done
    $PY "$here/bench/caldir_errors.py" "$REF" "$S/truth" --json "$R/ref.errors.json" > /dev/null
    cals="--cal reference=$REF"
    for method in sre epipolar; do [ -f "$R/$method.wall_s" ] && cals="$cals --cal $method=$R/$method"; done
    [ -f "$R/eval/summary.json" ] || [ "$EVAL_FRAMES" -eq 0 ] ||
    "$CLI" eval --session "$S" $cals --frames "$EVAL_FRAMES" --out "$R/eval" --force > "$R/eval.log" 2>&1 ||
      echo "== $preset seed $seed: eval exit $? (see $R/eval.log)"
    echo "== $preset seed $seed done ($(date -u +%H:%M:%S))"
  done
done

$PY - "$WORK" <<'PYEOF' | tee "$WORK/table.txt"
import glob, json, math, os, sys
work = sys.argv[1]
def load(p):
    try:
        return json.load(open(p))
    except Exception:
        return None
def bins(c, key="depth_vs_truth_target"):
    b = (c or {}).get(key, {}).get("bins", [])
    return " ".join(f"{x['range_min_m']:.0f}-{x['range_max_m']:.0f}:{x['bias_m']:+.2f}" for x in b
                    if x.get("count", 0) > 0 and x.get("bias_m") is not None) or "-"
hdr = (f"{'run':<28} {'method':<9} {'yaw':>8} {'pitch':>8} {'roll':>8} {'ratio%':>8} "
       f"{'|dy|px':>7} {'truth':>6} {'max|e|/s':>8} {'acc':>4} {'wall s':>7}  depth bias vs truth hull [m] per bin (truth's)")
print(hdr); print("-" * len(hdr))
rows = []
for R in sorted(glob.glob(f"{work}/runs/*")):
    run = os.path.basename(R)
    ev = load(f"{R}/eval/summary.json") or {}
    cals = ev.get("calibrations", {})
    tdy = (cals.get("truth", {}).get("rectification", {}) or {}).get("median_abs_dy_px")
    walls = {}
    for m in ("reference", "sre", "epipolar"):
        e = load(f"{R}/{'ref' if m == 'reference' else m}.errors.json")
        if e is None:
            continue
        wall = None
        if m != "reference" and os.path.exists(f"{R}/{m}.wall_s"):
            wall = float(open(f"{R}/{m}.wall_s").read())
            walls[m] = wall
        cj = load(f"{R}/{m}/calibration.json") if m != "reference" else {}
        acc = "-" if m == "reference" else ("yes" if (cj or {}).get("accepted") else
                                            ("no" if "accepted" in (cj or {}) else "n/a"))
        c = cals.get(m, {})
        dy = (c.get("rectification", {}) or {}).get("median_abs_dy_px")
        r = e["rig"]
        ns = [abs(v) for v in (e.get("nsigma") or {}).values() if v is not None and math.isfinite(v)]
        nsig = max(ns) if (ns and m != "reference") else None
        f = lambda v, d=4: "-" if v is None else f"{v:+.{d}f}"
        print(f"{run:<28} {m:<9} {f(r['yaw_err_deg']):>8} {f(r['pitch_err_deg']):>8} {f(r['roll_err_deg']):>8} "
              f"{f(r.get('focal_ratio_err_pct'), 3):>8} {('-' if dy is None else f'{dy:.3f}'):>7} "
              f"{('-' if tdy is None else f'{tdy:.3f}'):>6} {('-' if nsig is None else f'{nsig:.2f}'):>8} {acc:>4} {('-' if wall is None else f'{wall:.0f}'):>7}  "
              f"{bins(c)} ({bins(cals.get('truth'))})")
        rows.append((run, m, r, dy, tdy, wall, nsig, acc))
    if "sre" in walls and "epipolar" in walls:
        print(f"{run:<28} speed-up epipolar vs sre: {walls['sre'] / walls['epipolar']:.1f}x")
print()
epi = [x for x in rows if x[1] == "epipolar"]
def ok(x):
    run, m, r, dy, tdy, wall, nsig, acc = x
    s = [("yaw<=0.01", abs(r["yaw_err_deg"]) <= 0.01),
         ("roll,pitch<=0.02", max(abs(r["roll_err_deg"]), abs(r["pitch_err_deg"])) <= 0.02),
         ("every parameter within 3 sigma", nsig is None or nsig <= 3)]
    if dy is not None and tdy is not None:
        s.append(("|dy| within 0.01 of truth", abs(dy - tdy) <= 0.01))
    sre = [y for y in rows if y[0] == run and y[1] == "sre"]
    if sre and sre[0][5] and wall:
        s.append((">=3x faster", sre[0][5] / wall >= 3))
    return [n for n, v in s if not v]
for x in epi:
    fails = ok(x)
    tag = "" if x[7] == "yes" else f" (not accepted: the reference stays; figures of the estimate)"
    print(f"epipolar {x[0]:<28} " + ("PASS" if not fails else "FAIL: " + ", ".join(fails)) + tag)

# SRE against the self-calibration targets, per camera (a camera whose reference was already
# right, |REF fx err| < 0.02 %, counts as one that did not change).
print()
print(f"{'run':<28} {'acc':>4} {'fx L/R %':>16} {'REF fx L/R %':>16} {'proj L/R px':>13} "
      f"{'imager L/R':>13} {'REF proj L/R':>13}  targets")
for R in sorted(glob.glob(f"{work}/runs/*")):
    e, r = load(f"{R}/sre.errors.json"), load(f"{R}/ref.errors.json")
    cj = load(f"{R}/sre/calibration.json")
    if not e or not r or not cj:
        continue
    c, rc, rig = e["cameras"], r["cameras"], e["rig"]
    ns = [abs(v) for v in (e.get("nsigma") or {}).values() if v is not None and math.isfinite(v)]
    fails = []
    if cj.get("accepted"):
        if abs(rig["yaw_err_deg"]) > 0.01: fails.append("yaw")
        if max(abs(rig["roll_err_deg"]), abs(rig["pitch_err_deg"])) > 0.02: fails.append("roll/pitch")
        for side in ("left", "right"):
            fe = max(abs(c[side]["fx_err_pct"]), abs(c[side]["fy_err_pct"]))
            unchanged = abs(rc[side]["fx_err_pct"]) < 0.02
            if fe > 0.2: fails.append(f"{side} f")
            if unchanged and fe > abs(rc[side]["fx_err_pct"]) + 0.05: fails.append(f"{side} f worse than REF")
            if c[side]["proj_diff_median_px"] > 0.3: fails.append(f"{side} proj")
            if unchanged and c[side]["proj_diff_median_px"] > rc[side]["proj_diff_median_px"] + 0.05:
                fails.append(f"{side} proj worse than REF")
        if ns and max(ns) > 3: fails.append("coverage")
        verdict = "PASS" if not fails else "FAIL: " + ", ".join(fails)
    else:
        verdict = "not accepted: " + "; ".join(cj.get("acceptance", {}).get("reasons", []))[:80]
    g = lambda a, b, d=3: f"{a:+.{d}f}/{b:+.{d}f}"
    h = lambda a, b: f"{a:.3f}/{b:.3f}"
    print(f"{os.path.basename(R):<28} {'yes' if cj.get('accepted') else 'no':>4} "
          f"{g(c['left']['fx_err_pct'], c['right']['fx_err_pct']):>16} "
          f"{g(rc['left']['fx_err_pct'], rc['right']['fx_err_pct']):>16} "
          f"{h(c['left']['proj_diff_median_px'], c['right']['proj_diff_median_px']):>13} "
          f"{h(c['left']['proj_diff_imager_median_px'], c['right']['proj_diff_imager_median_px']):>13} "
          f"{h(rc['left']['proj_diff_median_px'], rc['right']['proj_diff_median_px']):>13}  {verdict}")
PYEOF
