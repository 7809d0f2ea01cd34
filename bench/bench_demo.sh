#!/bin/sh
# Measures `stereocal demo` wall time (target: < 10 minutes on 2 cores) and prints it.
#   bench/bench_demo.sh [BUILD_DIR] [extra demo args...]
set -e
BUILD=${1:-build}
[ $# -gt 0 ] && shift
OUT=$(mktemp -d /tmp/stereocal-demo-bench.XXXXXX)
START=$(date +%s.%N)
"$BUILD/bin/stereocal" demo --out "$OUT/demo" "$@"
END=$(date +%s.%N)
echo "demo wall time: $(awk "BEGIN{printf \"%.1f\", $END - $START}") s on $(nproc) cores (output in $OUT/demo)"
