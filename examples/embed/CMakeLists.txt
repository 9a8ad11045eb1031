# SPDX-License-Identifier: MIT
# A separate project using vkskin, in one of two ways (docs/library.md):
#   installed:          cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=<vkskin prefix>
#   from the sources:   cmake -S examples/embed -B build-embed -DVKSKIN_SOURCE_DIR=<vkskin checkout>
cmake_minimum_required(VERSION 3.25)
project(vkskin_embed LANGUAGES CXX)

set(VKSKIN_SOURCE_DIR "" CACHE PATH "A vkskin source tree to build with add_subdirectory instead of find_package")
# Where that build of vkskin goes (default: under this project's build tree).
set(VKSKIN_BINARY_DIR "${CMAKE_BINARY_DIR}/vkskin" CACHE PATH "Build folder of the vkskin subproject")
if(VKSKIN_SOURCE_DIR)
  # Only the libraries this program links are built; vkskin's tests, benchmarks and tool are off
  # by default in a subproject.
  add_subdirectory("${VKSKIN_SOURCE_DIR}" "${VKSKIN_BINARY_DIR}" EXCLUDE_FROM_ALL)
else()
  find_package(vkskin 0.1 REQUIRED)
endif()

add_executable(embed main.cpp)
target_link_libraries(embed PRIVATE vkskin::vkskin)

# The README's C++ example (scripts/readme_examples.py keeps the README's copy equal to it).
add_executable(quickstart quickstart.cpp)
target_link_libraries(quickstart PRIVATE vkskin::vkskin)
