#!/usr/bin/env bash
# The whole real-data table on one KITTI raw drive (docs/real-data.md "Self-calibration on KITTI
# drives"): the drive imported (`stereocal import-kitti`, its own rectified calibration as the
# initial CALDIR), both self-calibrations (SRE, epipolar) on the unchanged session and on sessions
# whose right camera was changed by a known amount (`stereocal perturb`), every calibration
# evaluated against the drive's LiDAR (`stereocal eval`, depth_vs_lidar), and one markdown table
# (bench/kitti_table.py).
#
#   bench/bench_kitti.sh DRIVE_DIR [--build B] [--work W] [--pair grey|colour] [--frames A:B]
#                        [--eval-frames N] [--runs "unchanged yaw0.05 ..."] [--json OUT]
#                        [--import-args "--oxts-timing nominal ..."]
#
# DRIVE_DIR: a DATE_drive_NNNN_sync or _extract folder (docs/kitti.md); --import-args: more
# import-kitti options (an extract drive's timing assumptions), passed as they are. --build: build folder (default
# build); --work: work folder (default B/bench/kitti/DRIVE-PAIR[-A_B]); inputs already in it are
# kept (delete a run's folder to redo it). --frames: KITTI frames A to B (default all);
# --eval-frames: pairs the LiDAR evaluation uses, evenly spaced (default 20; 0 = all, ~8 min per
# calibration on 2 shared cores). --runs: a subset of the fixed set below.
#
# The fixed set of changes (name: roll,pitch,yaw deg in calibration.json's relative_deg
# convention, right focal scale), each applied to the drive's unchanged session:
RUN_SET="unchanged:0,0,0:1 yaw0.05:0,0,0.05:1 yaw0.25:0,0,0.25:1 yaw0.5:0,0,0.5:1
rollpitch:0.1,-0.08,0:1 focal0.997:0,0,0:0.997 focal1.003:0,0,0:1.003
combined:0.05,-0.08,0.25:1.003"
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
DRIVE=""
BUILD=build
WORK=""
PAIR=grey
FRAMES=""
EVAL_FRAMES=20
RUNS=""
JSON=""
IMPORT_ARGS=""
usage="usage: bench_kitti.sh DRIVE_DIR [--build B] [--work W] [--pair grey|colour] [--frames A:B] [--eval-frames N] [--runs \"...\"] [--json OUT] [--import-args \"...\"]"
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD="$2"; shift ;;
    --work) WORK="$2"; shift ;;
    --pair) PAIR="$2"; shift ;;
    --frames) FRAMES="$2"; shift ;;
    --eval-frames) EVAL_FRAMES="$2"; shift ;;
    --runs) RUNS="$2"; shift ;;
    --json) JSON="$2"; shift ;;
    --import-args) IMPORT_ARGS="$2"; shift ;;
    -*) echo "bench_kitti: unknown option $1; $usage" >&2; exit 2 ;;
    *) [ -z "$DRIVE" ] || { echo "bench_kitti: one DRIVE_DIR only; $usage" >&2; exit 2; }
       DRIVE="$1" ;;
  esac
  shift
done
[ -n "$DRIVE" ] || { echo "bench_kitti: $usage" >&2; exit 2; }
[ -d "$DRIVE" ] || { echo "bench_kitti: $DRIVE is not a folder" >&2; exit 2; }
case "$PAIR" in grey|colour) ;; *) echo "bench_kitti: --pair grey|colour, not $PAIR" >&2; exit 2 ;; esac
CLI="$(cd "$BUILD" && pwd)/bin/stereocal"
PY=/usr/bin/python3
[ -x "$CLI" ] || { echo "bench_kitti: $CLI not built" >&2; exit 2; }
tag="$(basename "$(cd "$DRIVE" && pwd)")-$PAIR${FRAMES:+-${FRAMES/:/_}}"
WORK="${WORK:-$BUILD/bench/kitti/$tag}"
mkdir -p "$WORK/runs"
WORK="$(cd "$WORK" && pwd)"
echo "cores: $(nproc), load: $(cut -d' ' -f1-3 /proc/loadavg), drive: $DRIVE, pair: $PAIR," \
  "frames: ${FRAMES:-all}, eval frames: $EVAL_FRAMES, import args: ${IMPORT_ARGS:-none}," \
  "work: $WORK" >&2

# The unchanged session and the drive's calibration (the initial CALDIR of every run).
if [ ! -f "$WORK/cal/calibration.json" ]; then
  rc=0
  # shellcheck disable=SC2086  # IMPORT_ARGS: several options, split on purpose
  "$CLI" import-kitti --drive "$DRIVE" --out "$WORK/session" --calib-out "$WORK/cal" --pair "$PAIR" \
    ${FRAMES:+--frames "$FRAMES"} $IMPORT_ARGS --force > "$WORK/import.log" 2>&1 || rc=$?
  if [ "$rc" != 0 ]; then  # import-kitti's exit code: 2 for a bad drive, 1 for a failure
    echo "bench_kitti: import-kitti failed (exit $rc): $(tail -n 1 "$WORK/import.log")" >&2
    exit "$rc"
  fi
fi

selected() {  # NAME -> true when --runs is empty or names it; the unchanged run always (the
  # perturbed runs' recovery is measured against it)
  [ "$1" = unchanged ] || [ -z "$RUNS" ] || [[ " $RUNS " == *" $1 "* ]]
}

run_one() {  # NAME ROTATION FOCAL ORDER (the run's place in RUN_SET: the table's row order)
  local name="$1" rot="$2" focal="$3" R="$WORK/runs/$1" S="$WORK/session"
  mkdir -p "$R"
  printf '{"name": "%s", "right_rotation_deg": [%s], "right_focal_scale": %s, "order": %s}\n' \
    "$name" "$rot" "$focal" "$4" > "$R/change.json"
  if [ "$name" != unchanged ]; then
    S="$R/session"
    [ -f "$S/session.yaml" ] ||
      "$CLI" perturb --session "$WORK/session" --out "$S" --cal "$WORK/cal" \
        --right-rotation-deg "$rot" --right-focal-scale "$focal" --force > "$R/perturb.log" 2>&1 ||
      { echo "== $name: perturb failed (exit $?), see $R/perturb.log" >&2; return; }
  fi
  local cals="--cal init=$WORK/cal"
  for method in sre epipolar; do
    if [ ! -f "$R/$method.wall_s" ]; then
      local t0 rc=0
      t0=$(date +%s.%N)
      "$CLI" selfcal --method "$method" --session "$S" --init "$WORK/cal" --out "$R/$method" \
        --force > "$R/$method.log" 2>&1 || rc=$?
      echo "$(date +%s.%N) - $t0" | bc > "$R/$method.wall_s"
      echo "$rc" > "$R/$method.exit"
    fi
    [ "$(cat "$R/$method.exit")" = 0 ] && cals="$cals --cal $method=$R/$method"
  done
  # eval exits 3 on its rectification threshold; the LiDAR figures are written either way.
  if [ ! -f "$R/eval/summary.json" ]; then
    # shellcheck disable=SC2086  # cals: several options, split on purpose
    "$CLI" eval --session "$S" $cals --frames "$EVAL_FRAMES" --out "$R/eval" --force \
      > "$R/eval.log" 2>&1 || [ $? = 3 ] || echo "== $name: eval failed, see $R/eval.log" >&2
  fi
  echo "== $name done ($(date -u +%H:%M:%S))" >&2
}

order=0
for spec in $RUN_SET; do
  IFS=: read -r name rot focal <<< "$spec"
  if selected "$name"; then run_one "$name" "$rot" "$focal" "$order"; fi
  order=$((order + 1))
done
"$PY" "$here/bench/kitti_table.py" "$WORK" ${JSON:+--json "$JSON"} | tee "$WORK/table.md"
