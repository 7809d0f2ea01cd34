#!/usr/bin/env bash
# Accuracy campaign of stereocal selfcal: every sea preset and the forward-motion preset with a
# turn (harbour-turn), seeds 1-3, each against the onshore reference of its own seed, plus
# s2-facade with 20 % injected outliers. One table row per run (docs/selfcal.md "Campaign").
#
#   bench/bench_selfcal_campaign.sh [BUILD_DIR] [WORK_DIR] [--sessions DIR] [--refs DIR]
#        [--seeds "1 2 3"] [--presets "..."] [--resume] [--no-simulate] [--eval-frames N]
#
# Sessions: DIR/<preset>-seed<N>, DIR a colon-separated list searched in order (default:
# WORK_DIR/sessions; simulated into the first when missing, unless --no-simulate);
# references: DIR/onshore-seed<N> (default: WORK_DIR/ref, `stereocal calibrate` on the onshore
# session of that seed when missing). --resume keeps runs whose row already exists.
# Columns: yaw/pitch/roll error [deg]; fx/fy error per camera [%]; median projection difference
# per camera (mrcal.projection_diff, default focus radius, and the whole imager) [px]; the same
# for REF; max |error|/sigma over the free parameters; accepted; selfcal wall time [s];
# rectification median |dy| of the selfcal calibration and of truth [px] (stereocal eval); target
# depth bias against the true hull pose (selfcal and truth, nearest bin with data) and sigma_Z [m].
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
BUILD=build
WORK=""
SESSIONS=""
REFS=""
SEEDS="1 2 3"
PRESETS="s2-facade harbour-turn s1-apriltags traffic-approach traffic-crossing traffic-overtaken joyride"
RESUME=0
SIMULATE=1
EVAL_FRAMES=6
pos=0
while [ $# -gt 0 ]; do
  case "$1" in
    --sessions) SESSIONS="$2"; shift ;;
    --refs) REFS="$2"; shift ;;
    --seeds) SEEDS="$2"; shift ;;
    --presets) PRESETS="$2"; shift ;;
    --resume) RESUME=1 ;;
    --no-simulate) SIMULATE=0 ;;
    --eval-frames) EVAL_FRAMES="$2"; shift ;;
    *) if [ $pos -eq 0 ]; then BUILD="$1"; else WORK="$1"; fi; pos=$((pos + 1)) ;;
  esac
  shift
done
WORK="${WORK:-$BUILD/bench/selfcal-campaign}"
CLI="$BUILD/bin/stereocal"
PY=/usr/bin/python3
[ -x "$CLI" ] || { echo "bench_selfcal_campaign: $CLI not built" >&2; exit 2; }
mkdir -p "$WORK/runs"
SESSIONS="${SESSIONS:-$WORK/sessions}"
REFS="${REFS:-$WORK/ref}"
mkdir -p "${SESSIONS%%:*}"
ROWS="$WORK/rows.tsv"
touch "$ROWS"
echo "cores: $(nproc), load: $(cut -d' ' -f1-3 /proc/loadavg), seeds: $SEEDS"

session() {  # session PRESET SEED -> path (the first of the --sessions dirs; else simulated)
  local dir d
  for dir in ${SESSIONS//:/ }; do
    d="$dir/$1-seed$2"
    [ -f "$d/session.yaml" ] && { echo "$d"; return 0; }
  done
  [ $SIMULATE -eq 1 ] || return 1
  d="${SESSIONS%%:*}/$1-seed$2"
  mkdir -p "$(dirname "$d")"
  "$CLI" simulate --preset "$1" --seed "$2" --out "$d" --force --quiet >&2
  echo "$d"
}
reference() {  # reference SEED -> CALDIR
  local d="$REFS/onshore-seed$1"
  if [ ! -f "$d/calibration.json" ]; then
    mkdir -p "$REFS"
    "$CLI" calibrate --session "$(session onshore "$1")" --out "$d" --force --quiet >&2
  fi
  echo "$d"
}

# run NAME PRESET SEED [selfcal options...]
run() {
  local name="$1" preset="$2" seed="$3"
  shift 3
  if [ $RESUME -eq 1 ] && grep -q "^$name	" "$ROWS"; then return; fi
  local s ref out=$WORK/runs/$name
  s=$(session "$preset" "$seed") || { echo "$name	session missing (--no-simulate)" >> "$ROWS"; return; }
  ref=$(reference "$seed")
  local t0=$(date +%s.%N)
  "$CLI" selfcal --session "$s" --init "$ref" --out "$out" --force "$@" > "$out.log" 2>&1 ||
    { echo "$name	selfcal failed: $(tail -1 "$out.log")" >> "$ROWS"; return; }
  local t1=$(date +%s.%N)
  $PY "$here/bench/caldir_errors.py" "$out" "$s/truth" --json "$out/errors.json" > /dev/null
  $PY "$here/bench/caldir_errors.py" "$ref" "$s/truth" --json "$out/ref_errors.json" > /dev/null
  "$CLI" eval --session "$s" --cal "ref=$ref" --cal "sre=$out" --frames "$EVAL_FRAMES" \
    --out "$out.eval" --force > "$out.eval.log" 2>&1 || true
  $PY - "$name" "$out" "$(echo "$t1 - $t0" | bc)" >> "$ROWS" <<'PYEOF'
import json, os, sys
name, out, wall = sys.argv[1], sys.argv[2], float(sys.argv[3])
e = json.load(open(f"{out}/errors.json")); r = json.load(open(f"{out}/ref_errors.json"))
j = json.load(open(f"{out}/calibration.json"))
rig, c, rc = e["rig"], e["cameras"], r["cameras"]
ns = max((abs(v) for v in e["nsigma"].values()), default=float("nan"))
dy = dyt = bias = biast = sz = float("nan")
sp = f"{out}.eval/summary.json"
if os.path.exists(sp):
    cal = json.load(open(sp)).get("calibrations", {})
    def rect(n):
        v = (cal.get(n) or {}).get("rectification") or {}
        return v.get("median_abs_dy_px") if v.get("median_abs_dy_px") is not None else float("nan")
    def depth(n):
        bins = ((cal.get(n) or {}).get("depth_vs_truth_target") or {}).get("bins", [])
        bins = [b for b in bins if b.get("count", 0) > 0 and b.get("bias_m") is not None]
        return (bins[0]["bias_m"], bins[0]["sigma_z_m"]) if bins else (float("nan"), float("nan"))
    dy, dyt = rect("sre"), rect("truth")
    bias, sz = depth("sre")
    biast, _ = depth("truth")
f = lambda x, d=3: "nan" if x is None or x != x else f"{x:+.{d}f}"
g = lambda x, d=3: "nan" if x is None or x != x else f"{x:.{d}f}"
reasons = "; ".join(j.get("acceptance", {}).get("reasons", []))[:160]
print("\t".join([name, f(rig["yaw_err_deg"], 4), f(rig["pitch_err_deg"], 4), f(rig["roll_err_deg"], 4),
    f(c["left"]["fx_err_pct"]), f(c["left"]["fy_err_pct"]), f(c["right"]["fx_err_pct"]), f(c["right"]["fy_err_pct"]),
    f(rc["left"]["fx_err_pct"]), f(rc["right"]["fx_err_pct"]),
    g(c["left"]["proj_diff_median_px"]) + "/" + g(c["right"]["proj_diff_median_px"]),
    g(c["left"]["proj_diff_imager_median_px"]) + "/" + g(c["right"]["proj_diff_imager_median_px"]),
    g(rc["left"]["proj_diff_median_px"]) + "/" + g(rc["right"]["proj_diff_median_px"]),
    g(ns, 2), str(j.get("accepted")), f"{wall:.0f}", g(dy) + "/" + g(dyt),
    f(bias, 2) + "/" + f(biast, 2) + "/" + g(sz, 2), reasons]))
PYEOF
  tail -1 "$ROWS"
}

for seed in $SEEDS; do
  for p in $PRESETS; do run "$p-seed$seed" "$p" "$seed"; done
  [ "$seed" = "$(echo $SEEDS | cut -d' ' -f1)" ] &&
    run "s2-facade-seed$seed-outliers20" s2-facade "$seed" --inject-outliers 0.2
done

echo
echo "| run | yaw err [deg] | pitch | roll | fx/fy L [%] | fx/fy R [%] | REF fx L/R [%] | proj. diff L/R [px] | whole imager L/R | REF proj. diff L/R | max err/sigma | accepted | wall [s] | rect. median dy sre/truth [px] | depth bias sre/truth, sigma_Z [m] | reasons |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
awk -F'\t' 'NF > 5 { printf "| %s | %s | %s | %s | %s / %s | %s / %s | %s / %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, $18, $19 }
            NF <= 5 { printf "| %s | %s |\n", $1, $2 }' "$ROWS"
