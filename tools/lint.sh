#!/bin/sh
# Formatting and static analysis of the C++ and Python code (docs/development.md, "Lint").
#
# usage: tools/lint.sh [--all] [--base REF] [--format-only | --tidy-only | --python-only] [--jobs N] [--build DIR]
#
#   1. clang-format --dry-run --Werror (style: .clang-format) on every C++ file in core sim zhang
#      selfcal eval apps tests; lists the files that are not formatted.
#   2. clang-tidy (checks: .clang-tidy) on the production files, through the compile_commands.json
#      of the build folder (configured here when it has none). By default only the files changed
#      relative to REF (`git diff --name-only REF`; default origin/main when it exists, else
#      HEAD~1); a changed header brings in its sibling .cc and every production .cc that includes
#      it. --all: every production .cc. Findings in a header are printed once, not once per .cc.
#   3. ruff (rules: ruff.toml; pinned in .venv-workflow) on every Python file of the repository.
#
# Exit codes: 0 clean, 3 unformatted files or clang-tidy findings, 2 usage error or a tool or the
# build folder missing. Environment: BUILD (default build), JOBS (default 2), CLANG_FORMAT,
# CLANG_TIDY, RUFF (default .venv-workflow/bin/ruff).
set -eu
cd "$(dirname "$0")/.."

PRODUCTION_DIRS="core sim zhang selfcal eval apps"
FORMAT_DIRS="$PRODUCTION_DIRS tests"
BUILD="${BUILD:-build}"
JOBS="${JOBS:-2}"
CLANG_FORMAT="${CLANG_FORMAT:-clang-format}"
CLANG_TIDY="${CLANG_TIDY:-clang-tidy}"
RUFF="${RUFF:-.venv-workflow/bin/ruff}"
all=0
base=""
run_format=1
run_tidy=1
run_python=1

usage() {
  grep -m1 '^# usage:' "$0" | sed 's/^# //' >&2
  exit 2
}
while [ $# -gt 0 ]; do
  case "$1" in
    --all) all=1 ;;
    --base) [ $# -ge 2 ] || usage; base="$2"; shift ;;
    --format-only) run_tidy=0; run_python=0 ;;
    --tidy-only) run_format=0; run_python=0 ;;
    --python-only) run_format=0; run_tidy=0 ;;
    --jobs) [ $# -ge 2 ] || usage; JOBS="$2"; shift ;;
    --build) [ $# -ge 2 ] || usage; BUILD="$2"; shift ;;
    -h | --help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
      exit 0 ;;
    *) echo "lint: unknown argument '$1'" >&2; usage ;;
  esac
  shift
done

need() {
  command -v "$1" >/dev/null 2>&1 && return 0
  echo "lint: $1 not found (tools/setup.sh installs clang-format, clang-tidy and ruff)" >&2
  exit 2
}

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT INT TERM
status=0

# Tracked and new (not ignored) files, so a file not yet added is checked too.
cxx_files() {  # cxx_files DIR...
  git ls-files --cached --others --exclude-standard -- "$@" | grep -E '\.(h|cc)$' |
    while read -r f; do [ -f "$f" ] && echo "$f"; done | sort -u
}

if [ "$run_format" = 1 ]; then
  need "$CLANG_FORMAT"
  # shellcheck disable=SC2086
  cxx_files $FORMAT_DIRS > "$tmp/format-files"
  # One process for all files; a violation is reported as "FILE:LINE:COL: error: ...".
  xargs "$CLANG_FORMAT" --dry-run --Werror < "$tmp/format-files" > "$tmp/format-log" 2>&1 || true
  grep -E '^[^ :]+:[0-9]+:[0-9]+: (error|warning):' "$tmp/format-log" | cut -d: -f1 | sort -u \
    > "$tmp/unformatted"
  n_files="$(wc -l < "$tmp/format-files" | tr -d ' ')"
  n_bad="$(wc -l < "$tmp/unformatted" | tr -d ' ')"
  if [ "$n_bad" -gt 0 ]; then
    echo "lint: clang-format: $n_bad of $n_files files are not formatted" \
      "(fix: clang-format -i FILE...):"
    sed 's/^/  /' "$tmp/unformatted"
    status=3
  elif grep -q . "$tmp/format-log"; then
    echo "lint: clang-format failed:" >&2
    cat "$tmp/format-log" >&2
    exit 2
  else
    echo "lint: clang-format: $n_files files formatted"
  fi
fi

if [ "$run_tidy" = 1 ]; then
  need "$CLANG_TIDY"
  if [ ! -f "$BUILD/compile_commands.json" ]; then
    echo "lint: configuring $BUILD for its compile_commands.json"
    cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release > "$tmp/cmake-log" 2>&1 ||
      { cat "$tmp/cmake-log" >&2; echo "lint: cmake configure failed" >&2; exit 2; }
  fi
  # shellcheck disable=SC2086
  cxx_files $PRODUCTION_DIRS > "$tmp/production"
  if [ "$all" = 1 ]; then
    grep '\.cc$' "$tmp/production" > "$tmp/tidy-files" || true
    scope="all production files"
  else
    if [ -z "$base" ]; then
      if git rev-parse -q --verify origin/main >/dev/null; then base=origin/main; else base=HEAD~1; fi
    fi
    git rev-parse -q --verify "$base^{commit}" >/dev/null ||
      { echo "lint: --base $base: no such commit" >&2; exit 2; }
    # Changed (and new, untracked) production files that still exist.
    # shellcheck disable=SC2086
    { git diff --name-only "$base" -- $PRODUCTION_DIRS
      git ls-files --others --exclude-standard -- $PRODUCTION_DIRS; } |
      grep -E '\.(h|cc)$' | sort -u > "$tmp/changed" || true
    : > "$tmp/tidy-files"
    while read -r f; do
      [ -f "$f" ] || continue
      case "$f" in
        *.cc) echo "$f" ;;
        *.h)
          [ -f "${f%.h}.cc" ] && echo "${f%.h}.cc"
          grep '\.cc$' "$tmp/production" | xargs grep -l -F "#include \"$f\"" || true ;;
      esac
    done < "$tmp/changed" | sort -u > "$tmp/tidy-files"
    scope="files changed since $base"
  fi
  n_tidy="$(wc -l < "$tmp/tidy-files" | tr -d ' ')"
  if [ "$n_tidy" = 0 ]; then
    echo "lint: clang-tidy: no production file to check ($scope)"
  else
    if [ "$n_tidy" = 1 ]; then what="1 file"; else what="$n_tidy files"; fi
    echo "lint: clang-tidy on $what ($scope), $JOBS jobs"
    mkdir "$tmp/tidy"
    # One log per file (no interleaving). -w: compiler warnings are the GCC -Werror build's job;
    # here only the checks of .clang-tidy count.
    export CLANG_TIDY BUILD
    tr '\n' '\0' < "$tmp/tidy-files" | xargs -0 -P "$JOBS" -n 1 sh -c \
      '"$CLANG_TIDY" -p "$BUILD" --quiet --extra-arg=-w "$1" > "$0/$(echo "$1" | tr / _).log" 2>&1 || true' \
      "$tmp/tidy"
    # Each finding once (a header's finding comes from every .cc that includes it), then a count
    # per check.
    cat "$tmp/tidy"/*.log | /usr/bin/python3 -c '
import re, sys
head = re.compile(r"^(\S+):(\d+):(\d+): (warning|error): .*\[([\w.,-]+)\]$")
blocks, seen, current = [], set(), None
for line in sys.stdin:
    line = line.rstrip("\n")
    m = head.match(line)
    if m:
        key = m.group(1, 2, 3, 5)
        current = None if key in seen else []
        if current is not None:
            seen.add(key)
            blocks.append((m.group(5), current))
    elif re.match(r"^\d+ (warnings?|errors?)( and \d+ errors?)? generated\.$", line) or \
            line.startswith(("Suppressed ", "Use -header-filter", "Error while processing",
                             "Found compiler error")):
        current = None
        continue
    if current is not None:
        current.append(line)
counts = {}
for check, lines in blocks:
    print("\n".join(lines))
    counts[check] = counts.get(check, 0) + 1
if counts:
    print("lint: clang-tidy: %d findings:" % len(blocks))
    for check, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        print("  %5d %s" % (n, check))
    sys.exit(3)
print("lint: clang-tidy: no findings")
' || status=$?
  fi
fi

if [ "$run_python" = 1 ]; then
  need "$RUFF"
  git ls-files --cached --others --exclude-standard -- '*.py' |
    while read -r f; do [ -f "$f" ] && echo "$f"; done | sort -u > "$tmp/python-files"
  n_py="$(wc -l < "$tmp/python-files" | tr -d ' ')"
  # ruff exits 1 on findings and 2 on its own errors (a bad ruff.toml, an unreadable file).
  ruff_status=0
  tr '\n' '\0' < "$tmp/python-files" | xargs -0 "$RUFF" check --quiet --output-format concise \
    > "$tmp/ruff-log" 2>&1 || ruff_status=$?
  if [ "$ruff_status" = 0 ]; then
    echo "lint: ruff: $n_py Python files, no findings"
  elif grep -qE '^[^ :]+:[0-9]+:[0-9]+: ' "$tmp/ruff-log"; then
    sed 's/^/  /' "$tmp/ruff-log"
    echo "lint: ruff: $(grep -cE '^[^ :]+:[0-9]+:[0-9]+: ' "$tmp/ruff-log") findings in $n_py Python files"
    status=3
  else
    echo "lint: ruff failed:" >&2
    cat "$tmp/ruff-log" >&2
    exit 2
  fi
fi

exit "$status"
