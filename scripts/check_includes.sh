#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The public/private boundary (docs/library.md): a public header (include/vkskin/) includes only
# public headers, and the users of the public API (the CLI in src/app, examples/, python/) include
# only public headers and their own. Prints each offending line; exits 1 when there is one.
set -euo pipefail
cd "$(dirname "$0")/.."
bad=0
check() {  # check ALLOWED_REGEX FILES...: every quoted include must match
  local allowed="$1"
  shift
  local hits
  hits="$(grep -Hn '^#include "' "$@" | grep -Ev "#include \"($allowed)" || true)"
  if [ -n "$hits" ]; then
    echo "$hits"
    bad=1
  fi
}
mapfile -t public < <(find include/vkskin -name '*.hpp' | sort)
check 'vkskin/' "${public[@]}"
mapfile -t app < <(find src/app -name '*.[ch]pp' | sort)
check 'vkskin/|app/' "${app[@]}"
mapfile -t users < <(find examples python -name '*.[ch]pp' 2>/dev/null | sort)
if [ "${#users[@]}" -gt 0 ]; then
  check 'vkskin/' "${users[@]}"
fi
if [ "$bad" -ne 0 ]; then
  echo "check_includes: the lines above include a private header (src/) from a public header or a user of the public API" >&2
  exit 1
fi
echo "check_includes: ${#public[@]} public headers and ${#app[@]} CLI sources include only public headers"
