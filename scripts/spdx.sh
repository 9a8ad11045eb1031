#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Adds "SPDX-License-Identifier: MIT" to every project source, shader, CMake and script file that
# lacks it (after a #! line), in the file's comment style. --check changes nothing, lists the files
# without it and fails when there is one (a ctest test). Sample models (data/), test inputs and
# third-party files are not project sources and are left alone; they keep their own licenses.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=add
case "${1:-}" in
  --check) mode=check ;;
  "") ;;
  *) echo "usage: scripts/spdx.sh [--check]" >&2; exit 2 ;;
esac
tag="SPDX-License-Identifier: MIT"

# Project files: git's view (tracked and untracked-but-not-ignored) when this is a checkout.
list_files() {
  if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git ls-files --cached --others --exclude-standard
  else
    find . -path ./data -prune -o -path './build*' -prune -o -path ./tools/node_modules -prune \
      -o -type f -print | sed 's|^\./||'
  fi
}

# The comment leader for a project file, or nothing for files that are not sources.
leader() {
  local f="$1"
  case "$f" in
    data/* | tools/node_modules/* | */third_party/*) return ;;
  esac
  case "$f" in
    *.cpp | *.hpp | *.h | *.cc | *.comp | *.glsl | *.vert | *.frag | *.mjs | *.js | *.hpp.in) echo "//" ;;
    *.cmake | *.cmake.in | */CMakeLists.txt | CMakeLists.txt | *.sh | *.py | *.sbatch | *.yaml | *.yml | *.pc.in) echo "#" ;;
    *)
      # Extensionless scripts (.ci/run): by their #! line.
      if [[ "$(basename "$f")" != *.* ]] && head -c 2 "$f" 2>/dev/null | grep -q '^#!'; then echo "#"; fi ;;
  esac
}

missing=()
while IFS= read -r f; do
  [ -f "$f" ] || continue
  lead="$(leader "$f")"
  [ -n "$lead" ] || continue
  head -n 5 "$f" | grep -q "$tag" && continue
  missing+=("$f")
  [ "$mode" = add ] || continue
  tmp="$(mktemp)"
  if head -n 1 "$f" | grep -q '^#!'; then
    { head -n 1 "$f"; echo "$lead $tag"; tail -n +2 "$f"; } > "$tmp"
  else
    { echo "$lead $tag"; cat "$f"; } > "$tmp"
  fi
  cat "$tmp" > "$f"  # keeps the file's mode (scripts stay executable)
  rm -f "$tmp"
done < <(list_files)

if [ "$mode" = check ]; then
  if ((${#missing[@]})); then
    echo "spdx: ${#missing[@]} file(s) without \"$tag\" (run scripts/spdx.sh):"
    printf '  %s\n' "${missing[@]}"
    exit 1
  fi
  echo "spdx: every project source file carries \"$tag\""
else
  echo "spdx: added the header to ${#missing[@]} file(s)"
fi
