#!/usr/bin/env bash
# Render speed of the simulator: stereo pairs per second at 1224 x 1024 (rendering + blur + noise
# + PNG + truth depth; the one-off set-up of textures and per-camera rays is reported apart).
#   bench/bench_sim.sh [BUILD_DIR] [FRAMES] [THREADS] [PRESETS...]
# Defaults: build-sim (or build), 20 frames, 2 threads, presets s2-facade onshore.
# Prints one line per preset: "bench_sim PRESET: X pairs/s (N pairs, T threads, set-up S s)".
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-}"
if [[ -z "$build" ]]; then
  if [[ -x "$here/build-sim/bin/stereocal" ]]; then build="$here/build-sim"; else build="$here/build"; fi
fi
frames="${2:-20}"
threads="${3:-2}"
shift $(( $# > 3 ? 3 : $# )) || true
presets=("$@")
[[ ${#presets[@]} -eq 0 ]] && presets=(s2-facade onshore)
cli="$build/bin/stereocal"
[[ -x "$cli" ]] || { echo "bench_sim: $cli not built" >&2; exit 2; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "bench_sim: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for p in "${presets[@]}"; do
  line="$("$cli" simulate --preset "$p" --out "$out/$p" --frames "$frames" --threads "$threads" --quiet)"
  rate="$(sed -n 's/.* \([0-9.]*\) pairs\/s rendering.*/\1/p' <<<"$line")"
  setup="$(sed -n 's/.*set-up \([0-9.]*\) s.*/\1/p' <<<"$line")"
  size="$(du -sh "$out/$p" | cut -f1)"
  echo "bench_sim $p: $rate pairs/s ($frames pairs, $threads threads, set-up $setup s, $size on disk)"
  rm -rf "$out/$p"
done
