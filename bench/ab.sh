#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A/B timing of two revisions: builds the vkskin executable of REV_A and of REV_B (each a git
# worktree in a temporary folder, Release, ccache where installed), runs `vkskin bench --json
# [BENCH ARGS]` of the two alternately (round 1: A then B, round 2: B then A, ...) so that the
# drift of a busy machine falls on both, and prints per key the median of A and of B over the
# rounds and the ratio B/A: the median and the min-max of the per-round ratios (bench/ab_report.py).
#
#   bench/ab.sh REV_A REV_B [BENCH ARGS...]      e.g. bench/ab.sh 8b0cad9 HEAD --workloads W1
#   REV "." is this checkout's working tree, built in its build/ (uncommitted changes included).
#
# Environment:
#   AB_ROUNDS=N     rounds (default 5; each runs both revisions once)
#   AB_KEYS=REGEX   keys to print (Python regex searched in the key; default every key)
#   AB_BUILD_DIR=D  keep the worktrees and builds in D (one per commit) and reuse them on the next
#                   run, instead of a temporary folder removed at the end
#   AB_JOBS=N       build jobs (default nproc)
#   AB_OUT=D        also keep every run's JSON (A_1.json, B_1.json, ...) and report.json in D
#   AB_SETUP=0      skip each revision's scripts/setup.sh (its Debian packages) before its build
set -euo pipefail

if [ $# -lt 2 ]; then
  sed -n '3,20p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
rev_a=$1
rev_b=$2
shift 2
root=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
rounds=${AB_ROUNDS:-5}
jobs=${AB_JOBS:-$(nproc)}
case $rounds in '' | *[!0-9]* | 0) echo "error: AB_ROUNDS: '$rounds' is not a whole number >= 1" >&2; exit 2 ;; esac

resolve() {  # a commit's full sha; "." (the working tree) stands for HEAD
  local rev=$1
  [ "$rev" = . ] && rev=HEAD
  git -C "$root" rev-parse --verify --quiet "$rev^{commit}" || { echo "error: $1: not a commit" >&2; exit 2; }
}
sha_a=$(resolve "$rev_a")
sha_b=$(resolve "$rev_b")

if [ -n "${AB_BUILD_DIR:-}" ]; then
  work=$(mkdir -p "$AB_BUILD_DIR" && cd "$AB_BUILD_DIR" && pwd)
  keep_work=1
else
  work=$(mktemp -d "${TMPDIR:-/tmp}/vkskin-ab.XXXXXX")
  keep_work=0
fi
# Each run's JSON goes to its own folder unless AB_OUT names one, so that two A/B runs sharing
# AB_BUILD_DIR do not overwrite each other's results.
if [ -n "${AB_OUT:-}" ]; then runs=$AB_OUT; else runs=$(mktemp -d "$work/runs.XXXXXX"); fi
mkdir -p "$runs"
added=()
cleanup() {
  if [ "$keep_work" = 0 ]; then
    for dir in "${added[@]}"; do git -C "$root" worktree remove --force "$dir" >/dev/null 2>&1 || true; done
    rm -rf "$work"
    git -C "$root" worktree prune >/dev/null 2>&1 || true
  fi
}
trap cleanup EXIT

launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

# Sets `exe` to SHA's vkskin executable, building it first where needed.
build() {
  local sha=$1 src="$work/src-$1" lock
  # One build of a commit at a time, where A/B runs share AB_BUILD_DIR.
  exec {lock}>"$work/.build-$sha.lock"
  command -v flock >/dev/null 2>&1 && flock "$lock"
  if [ ! -d "$src" ]; then
    git -C "$root" worktree add --detach "$src" "$sha" >/dev/null 2>&1 || { echo "error: git worktree add $sha failed" >&2; exit 1; }
    added+=("$src")
  fi
  echo "ab: building ${sha:0:9} in $src/build" >&2
  # The revision's own packages (an old one may need others than today's).
  if [ "${AB_SETUP:-1}" = 1 ] && [ -f "$src/scripts/setup.sh" ]; then
    bash "$src/scripts/setup.sh" >"$work/setup-${sha:0:9}.log" 2>&1 || { cat "$work/setup-${sha:0:9}.log" >&2; exit 1; }
  fi
  if ! { cmake -S "$src" -B "$src/build" -DCMAKE_BUILD_TYPE=Release -DVKSKIN_TESTS=OFF -DVKSKIN_BENCH=OFF "${launcher[@]}" &&
         cmake --build "$src/build" --target vkskin -j"$jobs"; } >"$work/build-${sha:0:9}.log" 2>&1; then
    tail -n 40 "$work/build-${sha:0:9}.log" >&2
    echo "error: building ${sha:0:9} failed (log above)" >&2
    exit 1
  fi
  exe="$src/build/src/app/vkskin"
  exec {lock}>&-
}

# "." is this checkout as it is (its build/, brought up to date): uncommitted changes included.
build_rev() {
  if [ "$1" = . ]; then
    echo "ab: building the working tree in $root/build" >&2
    cmake --build "$root/build" --target vkskin -j"$jobs" >"$work/build-worktree.log" 2>&1 ||
      { tail -n 40 "$work/build-worktree.log" >&2; echo "error: building the working tree failed (run scripts/build.sh once)" >&2; exit 1; }
    exe="$root/build/src/app/vkskin"
  else
    build "$2"
  fi
}
build_rev "$rev_a" "$sha_a"
exe_a=$exe
build_rev "$rev_b" "$sha_b"
exe_b=$exe

bench() {  # bench LABEL EXE ROUND
  local out="$runs/$1_$3.json"
  echo "ab: round $3/$rounds: $1 (${2%/build/src/app/vkskin})" >&2
  if ! "$2" bench --json "${bench_args[@]}" >"$out" 2>"$runs/$1_$3.err"; then
    cat "$runs/$1_$3.err" >&2
    echo "error: bench of $1 failed in round $3" >&2
    exit 1
  fi
}
bench_args=("$@")
for ((r = 1; r <= rounds; ++r)); do
  if ((r % 2)); then bench A "$exe_a" "$r"; bench B "$exe_b" "$r"; else bench B "$exe_b" "$r"; bench A "$exe_a" "$r"; fi
done

echo "A = $rev_a (${sha_a:0:9}), B = $rev_b (${sha_b:0:9}); bench --json ${bench_args[*]}; $rounds rounds, alternated"
python3 "$root/bench/ab_report.py" --keys "${AB_KEYS:-}" --json "$runs/report.json" "$runs" "$rounds"
