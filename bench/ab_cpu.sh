#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# CPU time per frame of two vkskin executables, alternated: a measure that a loaded machine
# disturbs far less than wall time (bench/ab.sh), since it counts what the process itself ran
# (user + sys of all its threads, lavapipe's included), not the time it waited for a core.
# Per round and executable: `vkskin crowd --check 0 --frames LONG ARGS` minus the same with
# --frames SHORT, divided by LONG - SHORT, so that start-up, uploads and the shader JIT cancel.
# Round 1 runs A then B, round 2 B then A, and so on. Prints each round's ms per frame of A and B
# and their ratio B/A, then the medians and the min-max of the ratios.
#
#   bench/ab_cpu.sh EXE_A EXE_B [CROWD ARGS...]     e.g. bench/ab_cpu.sh old/vkskin build/src/app/vkskin --dqs
#
# Environment: AB_ROUNDS (default 5), AB_LONG (frames, default 13), AB_SHORT (default 3).
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n '3,13p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
exe_a=$1
exe_b=$2
shift 2
rounds=${AB_ROUNDS:-5}
long=${AB_LONG:-13}
short=${AB_SHORT:-3}
for n in "$rounds" "$long" "$short"; do
  case $n in '' | *[!0-9]*) echo "error: AB_ROUNDS/AB_LONG/AB_SHORT: '$n' is not a whole number" >&2; exit 2 ;; esac
done
((rounds >= 1 && long > short)) || { echo "error: need AB_ROUNDS >= 1 and AB_LONG > AB_SHORT" >&2; exit 2; }
for exe in "$exe_a" "$exe_b"; do [ -x "$exe" ] || { echo "error: $exe: not an executable" >&2; exit 2; }; done

cpu_seconds() {  # cpu_seconds EXE FRAMES: user + sys seconds of one crowd run
  local out
  out=$( { TIMEFORMAT='%U %S'; time "$1" crowd --check 0 --frames "$2" "${args[@]}" >/dev/null 2>"$err"; } 2>&1 ) ||
    { cat "$err" >&2; echo "error: $1 crowd failed" >&2; exit 1; }
  awk '{print $1 + $2}' <<<"$out"
}
per_frame() {  # per_frame EXE: CPU ms per frame
  local a b
  a=$(cpu_seconds "$1" "$long")
  b=$(cpu_seconds "$1" "$short")
  awk -v a="$a" -v b="$b" -v n=$((long - short)) 'BEGIN { printf "%.2f", 1000 * (a - b) / n }'
}
args=("$@")
err=$(mktemp)
trap 'rm -f "$err"' EXIT
results=()
echo "round  A ms/frame  B ms/frame  B/A   (CPU time; load average at the start of each round)"
for ((r = 1; r <= rounds; ++r)); do
  load=$(cut -d' ' -f1 /proc/loadavg)
  if ((r % 2)); then ta=$(per_frame "$exe_a"); tb=$(per_frame "$exe_b"); else tb=$(per_frame "$exe_b"); ta=$(per_frame "$exe_a"); fi
  ratio=$(awk -v a="$ta" -v b="$tb" 'BEGIN { printf "%.3f", b / a }')
  printf '%5d  %10s  %10s  %s   (load %s)\n' "$r" "$ta" "$tb" "$ratio" "$load"
  results+=("$ta $tb $ratio")
done
printf '%s\n' "${results[@]}" | python3 -c '
import statistics, sys
rows = [list(map(float, line.split())) for line in sys.stdin if line.strip()]
a, b, r = zip(*rows)
print(f"median A {statistics.median(a):.2f} ms, B {statistics.median(b):.2f} ms; B/A median {statistics.median(r):.3f}, min-max {min(r):.3f}-{max(r):.3f} ({len(r)} rounds)")
'
