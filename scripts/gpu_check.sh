#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One command for a machine with a real GPU: builds vkskin (Release), runs the conformance suite
# (the ctest tests labelled gpu, validation layer on) and `vkskin bench --json` on that GPU, then
# every measured alternative of the kernels (the pose schemes of `bench --compose`, the instances
# per skinning thread of `bench --chunk-instances`; picked on lavapipe, they may be wrong on a
# GPU), and writes one JSON report naming the fastest alternative per workload (frame_ms median).
#
#   scripts/gpu_check.sh [--out FILE] [--allow-cpu-device] [--build-dir DIR] [--no-build]
#                        [--tests REGEX] [--jobs N] [--quick] [-- BENCH ARGS...]
#
#   --out FILE          the report (default gpu_check.json in the current folder)
#   --allow-cpu-device  run even when the only Vulkan device is a CPU one (lavapipe): a smoke
#                       test of this script, not a GPU check (the report says so)
#   --build-dir DIR     build folder (default build/, through scripts/build.sh)
#   --no-build          use the existing build as it is
#   --tests REGEX       only the gpu tests matching REGEX (ctest -R); default all of them
#   --jobs N            ctest jobs (default 2)
#   --quick             every bench run with --frames 1 --warmup 0 --workloads W2 (a smoke test)
#   BENCH ARGS          passed to every bench run (e.g. --workloads W1,W2 --frames 30)
#
# The device: VKSKIN_DEVICE when set, else the first discrete GPU, else the first integrated one
# (vulkaninfo --summary); it is passed as VKSKIN_DEVICE to the tests and as --device to bench.
# Exit status: 0 when every test passed, 1 when a test or run failed (the report is written
# first), 2 for a usage error, 3 when there is no GPU (and --allow-cpu-device is not given).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=gpu_check.json
allow_cpu=0
build_dir=
no_build=0
tests_regex=
jobs=2
quick=0
bench_args=()
usage() { sed -n '3,27p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || usage; out=$2; shift 2 ;;
    --allow-cpu-device) allow_cpu=1; shift ;;
    --build-dir) [ $# -ge 2 ] || usage; build_dir=$2; shift 2 ;;
    --no-build) no_build=1; shift ;;
    --tests) [ $# -ge 2 ] || usage; tests_regex=$2; shift 2 ;;
    --jobs) [ $# -ge 2 ] || usage; jobs=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    --) shift; bench_args=("$@"); break ;;
    -h | --help) usage ;;
    *) echo "error: gpu_check: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case $jobs in '' | *[!0-9]* | 0) echo "error: gpu_check: --jobs: '$jobs' is not a whole number >= 1" >&2; exit 2 ;; esac
out=$(cd "$(dirname "$out")" && pwd)/$(basename "$out")

# The device, before any build: a machine without a GPU is refused at once.
command -v vulkaninfo >/dev/null 2>&1 || { echo "error: gpu_check: vulkaninfo not found (Debian package vulkan-tools; scripts/setup.sh installs it)" >&2; exit 1; }
summary=$(vulkaninfo --summary 2>/dev/null) || { echo "error: gpu_check: vulkaninfo --summary failed: no Vulkan loader or driver" >&2; exit 1; }
# One line per device: index, type, name.
devices=$(printf '%s\n' "$summary" | awk '
  /^GPU[0-9]+:/ { idx = substr($1, 4, length($1) - 4) }
  /deviceType/ { sub(/.*= */, ""); type[idx] = $0 }
  /deviceName/ { sub(/.*= */, ""); name[idx] = $0; order[n++] = idx }
  END { for (i = 0; i < n; ++i) printf "%s\t%s\t%s\n", order[i], type[order[i]], name[order[i]] }')
[ -n "$devices" ] || { echo "error: gpu_check: vulkaninfo lists no Vulkan device" >&2; exit 1; }
pick() { printf '%s\n' "$devices" | awk -F'\t' -v t="$1" '$2 == t { print; exit }'; }
if [ -n "${VKSKIN_DEVICE:-}" ]; then
  chosen=$(printf '%s\n' "$devices" | awk -F'\t' -v d="$VKSKIN_DEVICE" '$1 == d || index(tolower($3), tolower(d)) { print; exit }')
  [ -n "$chosen" ] || { echo "error: gpu_check: VKSKIN_DEVICE='$VKSKIN_DEVICE' names none of: $(printf '%s\n' "$devices" | cut -f3 | paste -sd, -)" >&2; exit 2; }
else
  chosen=$(pick PHYSICAL_DEVICE_TYPE_DISCRETE_GPU)
  [ -n "$chosen" ] || chosen=$(pick PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU)
  [ -n "$chosen" ] || chosen=$(printf '%s\n' "$devices" | head -n 1)
fi
IFS=$'\t' read -r device_index device_type device_name <<<"$chosen"
forced=0
if [ "$device_type" = PHYSICAL_DEVICE_TYPE_CPU ]; then
  if [ "$allow_cpu" = 0 ]; then
    echo "error: gpu_check: no GPU: the Vulkan device is '$device_name', a CPU device (lavapipe); this check is for a discrete GPU (--allow-cpu-device runs it anyway, as a smoke test)" >&2
    exit 3
  fi
  forced=1
  echo "gpu_check: warning: running on the CPU device '$device_name' (--allow-cpu-device): a smoke test, not a GPU check" >&2
fi
export VKSKIN_DEVICE=$device_index
echo "gpu_check: device $device_index: $device_name ($device_type)" >&2

if [ -z "$build_dir" ]; then
  build_dir=$root/build
  [ "$no_build" = 1 ] || { echo "gpu_check: building (scripts/build.sh)" >&2; bash "$root/scripts/build.sh"; }
else
  build_dir=$(mkdir -p "$build_dir" && cd "$build_dir" && pwd)
  if [ "$no_build" = 0 ]; then
    echo "gpu_check: building in $build_dir" >&2
    launcher=()
    command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
    { cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" &&
      cmake --build "$build_dir" -j"$(nproc)"; } >"$build_dir/gpu_check_build.log" 2>&1 ||
      { tail -n 40 "$build_dir/gpu_check_build.log" >&2; echo "error: gpu_check: build failed" >&2; exit 1; }
  fi
fi
exe=$build_dir/src/app/vkskin
[ -x "$exe" ] || { echo "error: gpu_check: $exe is missing (build first, or drop --no-build)" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/vkskin-gpu-check.XXXXXX")
trap 'rm -rf "$work"' EXIT
status=0

echo "gpu_check: conformance suite (ctest -L gpu${tests_regex:+ -R $tests_regex})" >&2
ctest_args=(--test-dir "$build_dir" -L gpu -j"$jobs" --timeout 900 --output-on-failure --output-junit "$work/tests.xml")
[ -n "$tests_regex" ] && ctest_args+=(-R "$tests_regex")
ctest "${ctest_args[@]}" >"$work/ctest.log" 2>&1 || status=1
tail -n 5 "$work/ctest.log" >&2

# name|bench arguments: the default kernels first (the report's "bench"), then each alternative.
alternatives=("default|")
for scheme in lane-two-pass workgroup; do alternatives+=("compose=$scheme|--compose $scheme"); done
for chunk in 1 2 4 8; do alternatives+=("chunk_instances=$chunk|--chunk-instances $chunk"); done
alternatives+=("dqs|--dqs")
quick_args=()
[ "$quick" = 1 ] && quick_args=(--frames 1 --warmup 0 --workloads W2)
i=0
for alt in "${alternatives[@]}"; do
  name=${alt%%|*}
  read -r -a args <<<"${alt#*|}"
  echo "gpu_check: bench ($name)" >&2
  if "$exe" bench --json --device "$device_index" "${quick_args[@]}" "${args[@]}" "${bench_args[@]}" >"$work/bench_$i.json" 2>"$work/bench_$i.err"; then
    printf '%s\t%s\t%s\n' "$name" "${alt#*|}" "$work/bench_$i.json" >>"$work/runs.tsv"
  else
    cat "$work/bench_$i.err" >&2
    printf '%s\t%s\t\n' "$name" "${alt#*|}" >>"$work/runs.tsv"
    status=1
  fi
  i=$((i + 1))
done

python3 "$root/scripts/gpu_check_report.py" --device-index "$device_index" --device-type "$device_type" \
  --device-name "$device_name" --forced-cpu "$forced" --commit "$(git -C "$root" rev-parse HEAD 2>/dev/null || echo unknown)" \
  --junit "$work/tests.xml" --runs "$work/runs.tsv" --out "$out" || status=1
echo "gpu_check: report $out" >&2
exit "$status"
