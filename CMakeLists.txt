# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(vkskin VERSION 0.1.0 LANGUAGES CXX)
include(GNUInstallDirs)

# Directory-scoped settings: they reach vkskin's own targets, never a parent project that adds
# vkskin with add_subdirectory. Build type and compile database only when vkskin is the top level.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Static libraries too, so that they link into a consumer's shared library (docs/library.md).
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

# VKSKIN_GPU=OFF builds the CPU layers only (math, model, cpu, io, scene, and the GPU evaluator's
# Vulkan-free frame planner); used by the sanitizer run.
option(VKSKIN_GPU "Build the Vulkan layers (vk, gpu, render) and everything that needs them" ON)
option(VKSKIN_TOOL "Build the vkskin command-line tool (needs CLI11 and VKSKIN_GPU)" ${PROJECT_IS_TOP_LEVEL})
option(VKSKIN_TESTS "Build the tests (needs GoogleTest)" ${PROJECT_IS_TOP_LEVEL})
option(VKSKIN_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(VKSKIN_INSTALL "Generate the install rules and the vkskin CMake package" ${PROJECT_IS_TOP_LEVEL})
option(VKSKIN_WARNINGS "Compile vkskin's own targets with -Wall -Wextra -Wpedantic" ${PROJECT_IS_TOP_LEVEL})
option(VKSKIN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VKSKIN_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# The vkskin Python module (python/, docs/python.md): ON at top level when pybind11 and a Python 3
# with numpy are found (cmake/python.cmake); it needs VKSKIN_GPU.
include(cmake/python.cmake)
if(VKSKIN_TOOL AND NOT VKSKIN_GPU)
  message(STATUS "vkskin: VKSKIN_GPU=OFF, the vkskin tool is not built")
  set(VKSKIN_TOOL OFF)
endif()

if(VKSKIN_WARNINGS)
  add_compile_options(-Wall -Wextra -Wpedantic)
endif()
if(VKSKIN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
if(VKSKIN_GPU)
  find_package(Vulkan REQUIRED)
  find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
endif()
if(VKSKIN_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()

# vkskin/version.hpp from project(VERSION), installed beside the public headers.
configure_file(cmake/version.hpp.in "${PROJECT_BINARY_DIR}/generated/vkskin/version.hpp" @ONLY)

# Where the sample models live (copied into the project with their attribution).
set(VKSKIN_MODELS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data/models")
# BrainStem.glb may not be copied (Poser EULA): tests read it from here and skip when absent.
set(VKSKIN_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared")

# Layers, each depending only on those before it.
# The private headers ("gpu/records.hpp"): seen by vkskin's own libraries, tool, tests and
# benchmarks (this directory and below), never by a consumer's targets.
include_directories("${PROJECT_SOURCE_DIR}/src")
add_subdirectory(src/math)
add_subdirectory(src/model)
add_subdirectory(src/cpu)
add_subdirectory(src/io)
add_subdirectory(src/scene)
if(VKSKIN_GPU)
  add_subdirectory(shaders)
  add_subdirectory(src/vk)
endif()
# src/gpu's host-side planner (vkskin_gpu_plan) builds without Vulkan too; the rest needs it.
add_subdirectory(src/gpu)
if(VKSKIN_GPU)
  add_subdirectory(src/runtime)
  add_subdirectory(src/render)
endif()
# The tool: a user of the public headers (scripts/check_includes.sh).
if(VKSKIN_GPU AND VKSKIN_TOOL)
  add_subdirectory(src/app)
endif()
if(VKSKIN_PYTHON)
  add_subdirectory(python)
endif()

# vkskin::vkskin (every library) and vkskin::cpu (the Vulkan-free ones), in the build tree for
# add_subdirectory users and exported by the package (cmake/install.cmake).
include(cmake/targets.cmake)
if(VKSKIN_INSTALL)
  include(cmake/install.cmake)
endif()

if(VKSKIN_TESTS)
  # Every project source carries its SPDX license line (scripts/spdx.sh adds missing ones).
  add_test(NAME spdx_headers COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/spdx.sh" --check)
  set_tests_properties(spdx_headers PROPERTIES LABELS cpu)
  # No public header includes a private one; the CLI, examples and Python module use only the public API.
  add_test(NAME public_includes COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check_includes.sh")
  # The README's examples are the files the package checks build and run.
  add_test(NAME readme_examples COMMAND python3 "${PROJECT_SOURCE_DIR}/scripts/readme_examples.py" --check)
  # The API reference (Doxygen) of the public headers builds without a warning.
  add_test(NAME api_docs COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/docs.sh" "${PROJECT_BINARY_DIR}/docs")
  set_tests_properties(public_includes readme_examples api_docs PROPERTIES LABELS cpu)
  foreach(layer math model cpu io scene gpu_plan)
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/tests/${layer}/CMakeLists.txt")
      add_subdirectory(tests/${layer})
    endif()
  endforeach()
  if(VKSKIN_GPU)
    set(gpu_test_layers gpu)
    # tests/render and tests/app run the vkskin tool.
    if(VKSKIN_TOOL)
      list(APPEND gpu_test_layers render app)
    endif()
    foreach(layer ${gpu_test_layers})
      if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/tests/${layer}/CMakeLists.txt")
        add_subdirectory(tests/${layer})
      endif()
    endforeach()
  endif()
endif()
if(VKSKIN_FUZZ AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt")
  add_subdirectory(fuzz)
endif()
if(VKSKIN_BENCH AND VKSKIN_GPU AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
