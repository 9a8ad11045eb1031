# SPDX-License-Identifier: MIT
# Builds against an installed vkskin (scripts/test.sh: cmake -S tests/package -DCMAKE_PREFIX_PATH=
# <prefix>): every installed header is compiled alone, in a generated translation unit of its own
# (twice, for the include guard), with nothing but the package's include directories: a header
# that needs a header that is not installed fails here. The Vulkan-free layers' headers compile
# against vkskin::cpu as well (no Vulkan on their include path).
cmake_minimum_required(VERSION 3.25)
project(vkskin_package_check LANGUAGES CXX)
find_package(vkskin 0.1 REQUIRED COMPONENTS cpu)  # and gpu, unless vkskin was built with VKSKIN_GPU=OFF

get_target_property(include_dirs vkskin::math INTERFACE_INCLUDE_DIRECTORIES)
list(GET include_dirs 0 include_root)  # <prefix>/include
set(public_root "${include_root}/vkskin")
file(GLOB_RECURSE headers RELATIVE "${include_root}" "${public_root}/*.hpp")
list(LENGTH headers header_count)
if(header_count LESS 10)
  message(FATAL_ERROR "only ${header_count} headers under ${public_root}")
endif()

set(all_sources)
set(cpu_sources)
foreach(header ${headers})
  # A quoted include must name an installed header (clearer than the compiler's error).
  file(STRINGS "${include_root}/${header}" includes REGEX "^#include \"")
  foreach(line ${includes})
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" included "${line}")
    if(NOT EXISTS "${include_root}/${included}")
      message(SEND_ERROR "${header} includes \"${included}\", which is not installed")
    endif()
  endforeach()
  string(MAKE_C_IDENTIFIER "${header}" name)
  set(tu "${CMAKE_BINARY_DIR}/tu/${name}.cpp")
  file(CONFIGURE OUTPUT "${tu}" CONTENT "#include <${header}>\n#include <${header}>\n" @ONLY)
  list(APPEND all_sources "${tu}")
  if(header MATCHES "^vkskin/(math|model|cpu|io|scene)/" OR header STREQUAL "vkskin/version.hpp")
    list(APPEND cpu_sources "${tu}")
  endif()
endforeach()

if(vkskin_gpu_FOUND)
  add_library(headers_alone OBJECT ${all_sources})
  target_link_libraries(headers_alone PRIVATE vkskin::vkskin)
elseif(NOT all_sources STREQUAL cpu_sources)
  message(SEND_ERROR "a VKSKIN_GPU=OFF install has headers of the GPU layers")
endif()
add_library(cpu_headers_alone OBJECT ${cpu_sources})
target_link_libraries(cpu_headers_alone PRIVATE vkskin::cpu)
list(LENGTH cpu_sources cpu_count)
message(STATUS "vkskin package check: ${header_count} headers alone, ${cpu_count} of them also against vkskin::cpu")

# [[nodiscard]] on the frame API: discarding a Status must not compile with -Werror=unused-result
# (the same call that keeps its Status must).
if(NOT vkskin_gpu_FOUND)
  return()
endif()
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
foreach(keep 0 1)
  set(source "${CMAKE_BINARY_DIR}/discard_${keep}.cpp")
  file(WRITE "${source}" "#include <vkskin/gpu/evaluator.hpp>\nvoid frame(vkskin::gpu::Evaluator& e) {\n")
  if(keep)
    file(APPEND "${source}" "  const vkskin::gpu::Status s = e.evaluate({});\n  (void)s;\n}\n")
  else()
    file(APPEND "${source}" "  e.evaluate({});\n}\n")
  endif()
  try_compile(compiles "${CMAKE_BINARY_DIR}/discard_${keep}" "${source}"
    LINK_LIBRARIES vkskin::vkskin
    COMPILE_DEFINITIONS -Werror=unused-result
    CXX_STANDARD 20
    OUTPUT_VARIABLE discard_log)
  if(keep AND NOT compiles)
    message(FATAL_ERROR "a kept Status does not compile:\n${discard_log}")
  elseif(NOT keep AND compiles)
    message(FATAL_ERROR "discarding Evaluator::evaluate's Status compiles: [[nodiscard]] is missing")
  endif()
  unset(compiles CACHE)
endforeach()
