#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# vkskin as a package (docs/library.md), after scripts/build.sh: installs build/ into a temporary
# prefix, then
#   - builds examples/embed against it with find_package(vkskin) and runs it on CesiumMan.glb, and
#     the README's C++ example (quickstart) as written,
#   - builds the same source with pkg-config (vkskin.pc) and runs it,
#   - compiles every installed header alone against the package (tests/package),
#   - runs the installed tool's --version,
#   - runs examples/python/quickstart.py against the installed Python module (PYTHONPATH set to
#     the prefix's site-packages folder only), when the build has VKSKIN_PYTHON on,
#   - configures examples/embed with add_subdirectory of this source tree, CLI11 and GoogleTest
#     made unfindable (a subproject must not need them), and with ccache (or
#     VKSKIN_PACKAGE_SUBDIR_BUILD=1) builds it and runs it on the built-in W1 character.
# Extra arguments go to every cmake configure (scripts/test.sh passes the ccache launcher). The
# consumer builds live under build-package/ (inside the worktree, so ccache's base_dir applies).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
echo "== install into a temporary prefix; examples/embed and the headers against it"
prefix="$(mktemp -d)"
trap 'rm -rf "$prefix"' EXIT
work="$root/build-package"
log="$work/package.log"
mkdir -p "$work"
: > "$log"
step() {  # step DESCRIPTION COMMAND...: runs it into the log, shows the log's end when it fails
  local what="$1"
  shift
  echo "-- $what"
  "$@" >> "$log" 2>&1 || { tail -n 60 "$log"; echo "test_package: failed: $what" >&2; exit 1; }
}
config=(-DCMAKE_BUILD_TYPE=Release "$@")

step "cmake --install build --prefix $prefix" cmake --install build --prefix "$prefix"
for private in gpu/records.hpp gpu/status.hpp io/detail.hpp scene/json.hpp; do
  if [ -e "$prefix/include/vkskin/$private" ]; then
    echo "test_package: private header $private was installed" >&2
    exit 1
  fi
done

version="$("$prefix/bin/vkskin" --version)"
expected="vkskin $(sed -n 's/^project(vkskin VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)"
[ "$version" = "$expected" ] || { echo "test_package: vkskin --version printed '$version', expected '$expected'" >&2; exit 1; }
echo "-- installed tool: $version"

rm -rf "$work/installed"
step "examples/embed with find_package(vkskin)" \
  cmake -S examples/embed -B "$work/installed" -DCMAKE_PREFIX_PATH="$prefix" "${config[@]}"
step "build" cmake --build "$work/installed" -j"$(nproc)"
"$work/installed/embed" data/models/CesiumMan.glb
echo "-- the README's C++ example (examples/embed/quickstart.cpp), as built against the package"
"$work/installed/quickstart"

pc_flags="$(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs vkskin)"
step "examples/embed with pkg-config" \
  c++ -std=c++20 -O1 examples/embed/main.cpp -o "$work/embed_pkgconfig" $pc_flags
"$work/embed_pkgconfig" data/models/CesiumMan.glb

# The Python module as installed: only the prefix on PYTHONPATH, the example run as written from a
# folder where its relative path data/models/... resolves.
python_on="$(sed -n 's/^VKSKIN_PYTHON:BOOL=//p' build/CMakeCache.txt)"
if [ "$python_on" = ON ]; then
  python_exe="$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' build/CMakeCache.txt)"
  python_dir="$prefix/$(sed -n 's/^VKSKIN_PYTHON_INSTALL_DIR:[A-Z]*=//p' build/CMakeCache.txt)"
  rm -rf "$work/python"
  mkdir -p "$work/python"
  ln -s "$root/data" "$work/python/data"
  module="$(cd "$work/python" && PYTHONPATH="$python_dir" "$python_exe" -c 'import vkskin; print(vkskin.__file__)')"
  case "$module" in
    "$python_dir"/*) echo "-- installed Python module: ${module#"$prefix"/}" ;;
    *) echo "test_package: the Python example would import $module, not the installed module" >&2; exit 1 ;;
  esac
  (cd "$work/python" && PYTHONPATH="$python_dir" PYTHONDONTWRITEBYTECODE=1 "$python_exe" "$root/examples/python/quickstart.py")
  [ -s "$work/python/CesiumMan.png" ] || { echo "test_package: quickstart.py wrote no CesiumMan.png" >&2; exit 1; }
else
  echo "-- Python module not built (VKSKIN_PYTHON=OFF): quickstart.py not run"
fi

rm -rf "$work/headers"
step "every installed header alone (tests/package)" \
  cmake -S tests/package -B "$work/headers" -DCMAKE_PREFIX_PATH="$prefix" "${config[@]}"
step "build" cmake --build "$work/headers" -j"$(nproc)"

# The subproject's own build folder sits at build/'s depth, so that ccache (base_dir) finds the
# objects of the main build; VKSKIN_WARNINGS=ON gives it the same compile lines.
rm -rf "$work/subdir" "$root/build-subproject"
step "examples/embed with add_subdirectory (no CLI11, no GoogleTest)" \
  cmake -S examples/embed -B "$work/subdir" -DVKSKIN_SOURCE_DIR="$root" -DVKSKIN_BINARY_DIR="$root/build-subproject" \
  -DVKSKIN_WARNINGS=ON -DCMAKE_DISABLE_FIND_PACKAGE_CLI11=ON -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON "${config[@]}"
# Building it compiles every library once more: cheap with ccache (hits from build/), minutes on a
# slow machine without it, so there only the configure step runs unless asked for.
if [[ " $* " == *ccache* || "${VKSKIN_PACKAGE_SUBDIR_BUILD:-0}" == 1 ]]; then
  step "build" cmake --build "$work/subdir" -j"$(nproc)"
  "$work/subdir/embed"
else
  echo "-- add_subdirectory build skipped: no ccache (VKSKIN_PACKAGE_SUBDIR_BUILD=1 builds it anyway)"
fi
