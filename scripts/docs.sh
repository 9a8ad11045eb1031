#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The API reference of the public headers with Doxygen (Debian doxygen, installed by
# scripts/setup.sh): build/docs/html/index.html. Any Doxygen warning fails (a ctest test).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-build/docs}"
mkdir -p "$out"
log="$out/doxygen.log"
( cat docs/Doxyfile; echo "OUTPUT_DIRECTORY = $out" ) | doxygen - > "$log" 2>&1 || {
  cat "$log" >&2
  echo "docs: doxygen failed or warned (log above)" >&2
  exit 1
}
if [ -s "$log" ]; then
  cat "$log" >&2
  echo "docs: doxygen printed warnings (above)" >&2
  exit 1
fi
echo "docs: $(find "$out/html" -name '*.html' | wc -l) pages in $out/html (open $out/html/index.html)"
