#!/usr/bin/env bash
# SRE with the right image's vertical saddle held at 0 and estimated (right.vertical_saddle, its
# default), on the realistic campaign's sessions (saddle 0.009), a clean simulated one (no saddle)
# and, when given, KITTI drive 0005's unchanged and "combined" sessions
# (docs/selfcal.md "The right image's vertical saddle as an SRE nuisance").
#
#   bench/bench_vertical_saddle.sh BUILD_DIR [WORK_DIR] [CAMPAIGN_DIR] [KITTI_WORK]
#
# WORK_DIR: default BUILD_DIR/bench/vertical-saddle. CAMPAIGN_DIR: sessions/<preset>-seed1
# (simulated with --realistic-errors) and ref/onshore-seed1; what it lacks (or all, without it) is
# simulated and calibrated into WORK_DIR/campaign (24 pairs a session, as the campaign's).
# KITTI_WORK: bench/bench_kitti.sh's work dir (session, cal, runs/combined/{session,change.json}).
# Errors against the truth: bench/caldir_errors.py; the KITTI recovery: bench/kitti_table.py's
# change_from. Runs already in WORK_DIR are kept.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
[ $# -ge 1 ] || { echo "usage: $0 BUILD_DIR [WORK_DIR] [CAMPAIGN_DIR] [KITTI_WORK]" >&2; exit 2; }
CLI="$(cd "$1" && pwd)/bin/stereocal"
WORK="${2:-$1/bench/vertical-saddle}"
CAMPAIGN="${3:-}"
KITTI="${4:-}"
PY=/usr/bin/python3
[ -x "$CLI" ] || { echo "bench_vertical_saddle: $CLI not built" >&2; exit 2; }
OWN="$WORK/campaign"

session() {  # PRESET -> a seed-1 sea session with the real-data errors (simulated when missing)
  local d="$CAMPAIGN/sessions/$1-seed1"
  [ -n "$CAMPAIGN" ] && [ -f "$d/session.yaml" ] && { echo "$d"; return; }
  d="$OWN/sessions/$1-seed1"
  [ -f "$d/session.yaml" ] || "$CLI" simulate --preset "$1" --seed 1 --frames 24 \
    --realistic-errors --out "$d" --force --quiet > /dev/null
  echo "$d"
}

REF="$CAMPAIGN/ref/onshore-seed1"
if [ -z "$CAMPAIGN" ] || [ ! -f "$REF/calibration.json" ]; then
  REF="$OWN/ref/onshore-seed1"
  if [ ! -f "$REF/calibration.json" ]; then
    [ -f "$OWN/ref-sessions/onshore-seed1/session.yaml" ] ||
      "$CLI" simulate --preset onshore --seed 1 --out "$OWN/ref-sessions/onshore-seed1" \
        --force --quiet > /dev/null
    "$CLI" calibrate --session "$OWN/ref-sessions/onshore-seed1" --out "$REF" --force --quiet >&2
  fi
fi
mkdir -p "$WORK/runs"
HELD="--free default,-right.vertical_saddle"

run() {  # NAME SESSION INIT [selfcal options]
  local name="$1" s="$2" init="$3"
  shift 3
  [ -f "$WORK/runs/$name/calibration.json" ] && return 0
  # shellcheck disable=SC2068  # options, split on purpose
  nice -n 5 "$CLI" selfcal --session "$s" --init "$init" --out "$WORK/runs/$name" --force $@ \
    > "$WORK/runs/$name.log" 2>&1 || echo "== $name: selfcal exit $? (see $WORK/runs/$name.log)"
  if [ -d "$s/truth" ] && [ -f "$WORK/runs/$name/calibration.json" ]; then
    $PY "$here/bench/caldir_errors.py" "$WORK/runs/$name" "$s/truth" \
      --json "$WORK/runs/$name.errors.json" > /dev/null
  fi
}

[ -f "$WORK/clean/session.yaml" ] ||
  "$CLI" simulate --preset s2-facade --seed 1 --frames 24 --out "$WORK/clean" --force --quiet
for p in s2-facade harbour-turn traffic-overtaken; do
  run "$p-held" "$(session "$p")" "$REF" "$HELD"
  run "$p-free" "$(session "$p")" "$REF"
done
run clean-held "$WORK/clean" "$REF" "$HELD"
run clean-free "$WORK/clean" "$REF"
if [ -n "$KITTI" ]; then
  for v in held free; do
    opt="--lidar-check-frames 0"
    [ "$v" = held ] && opt="$opt $HELD"
    run "k0005-unchanged-$v" "$KITTI/session" "$KITTI/cal" "$opt"
    run "k0005-combined-$v" "$KITTI/runs/combined/session" "$KITTI/cal" "$opt"
  done
fi

$PY - "$WORK" "$KITTI" <<'PYEOF'
import json, math, os, sys
work, kitti = sys.argv[1], sys.argv[2]
def load(p):
    return json.load(open(p)) if os.path.exists(p) else None
def saddle(cj):
    st = cj["state"]
    if "right.vertical_saddle" not in (st.get("free") or []):
        return "-"
    i = st["names"].index("right.vertical_saddle")
    return f"{st['values'][i]:+.4f} +- {st['sigma'][i]:.4f}"
print("| session | SRE yaw / pitch / roll err [deg] | coverage | accepted | c | held-out [px] |")
print("|---|---|---|---|---|---|")
for p in ("s2-facade", "harbour-turn", "traffic-overtaken", "clean"):
    for v in ("held", "free"):
        e, cj = load(f"{work}/runs/{p}-{v}.errors.json"), load(f"{work}/runs/{p}-{v}/calibration.json")
        if not e or not cj:
            continue
        r = e["rig"]
        ns = {k: abs(x) for k, x in e["nsigma"].items() if x is not None and math.isfinite(x)}
        w = max(ns, key=ns.get)
        print(f"| {p} {v} | {r['yaw_err_deg']:+.4f} / {r['pitch_err_deg']:+.4f} / "
              f"{r['roll_err_deg']:+.4f} | {ns[w]:.2f} ({w}) | {'yes' if cj['accepted'] else 'no'} | "
              f"{saddle(cj)} | {cj['acceptance']['held_out']['new_median_px']:.3f} |")
PYEOF
if [ -n "$KITTI" ]; then
  $PY - "$WORK" "$KITTI" "$here/bench" <<'PYEOF'
import json, os, sys
work, kitti, bench = sys.argv[1:4]
sys.path.insert(0, bench)
import numpy as np  # noqa: E402
from kitti_table import calibration, relative_deg  # noqa: E402
known = np.asarray(json.load(open(f"{kitti}/runs/combined/change.json"))["right_rotation_deg"])
init = calibration(f"{kitti}/cal/calibration.json")
print()
print("| KITTI 0005 | unchanged: move roll / pitch / yaw [deg] | combined: recovery err roll / pitch / yaw [deg] | coverage |")
print("|---|---|---|---|")
for v in ("held", "free"):
    u, c = f"{work}/runs/k0005-unchanged-{v}", f"{work}/runs/k0005-combined-{v}"
    if not (os.path.exists(f"{u}/calibration.json") and os.path.exists(f"{c}/calibration.json")):
        continue
    cu, cc = calibration(f"{u}/calibration.json"), calibration(f"{c}/calibration.json")
    mv = relative_deg(init["left_from_right"].T @ cu["left_from_right"])
    d = relative_deg(cu["left_from_right"].T @ cc["left_from_right"]) - known
    cov = {n: abs(x) / cc["sigma"][n] for n, x in zip(("roll", "pitch", "yaw"), d)}
    w = max(cov, key=cov.get)
    print(f"| {v} | {mv[0]:+.4f} / {mv[1]:+.4f} / {mv[2]:+.4f} | {d[0]:+.4f} / {d[1]:+.4f} / "
          f"{d[2]:+.4f} | {cov[w]:.2f} ({w}) |")
PYEOF
fi
