# SPDX-License-Identifier: MIT
# tests/app/cli.hpp's scratch folders, under this build tree.
add_compile_definitions(VKSKIN_TEST_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch")

# The snapshot renderer on the Vulkan device (validation layer on; any message fails a test),
# `vkskin snapshot` run as a user would, and scene pictures against the scene library's reference.
add_executable(vkskin_render_tests renderer_test.cpp snapshot_cli_test.cpp scene_picture_test.cpp recorded_frame_test.cpp)
target_include_directories(vkskin_render_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(vkskin_render_tests PRIVATE vkskin_render vkskin_shaders vkskin_scene vkskin_io vkskin_cpu nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(vkskin_render_tests vkskin)
target_compile_definitions(vkskin_render_tests PRIVATE
  VKSKIN_EXE="$<TARGET_FILE:vkskin>"
  VKSKIN_MODELS_DIR="${VKSKIN_MODELS_DIR}"
  VKSKIN_SCENES_DIR="${PROJECT_SOURCE_DIR}/data/scenes")
gtest_discover_tests(vkskin_render_tests PROPERTIES LABELS gpu DISCOVERY_TIMEOUT 60)

# `vkskin merge` (no device: label cpu; the vkskin executable exists only in VKSKIN_GPU builds).
add_executable(vkskin_merge_cli_tests merge_cli_test.cpp)
target_include_directories(vkskin_merge_cli_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(vkskin_merge_cli_tests PRIVATE vkskin_io vkskin_cpu nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(vkskin_merge_cli_tests vkskin)
target_compile_definitions(vkskin_merge_cli_tests PRIVATE
  VKSKIN_EXE="$<TARGET_FILE:vkskin>"
  VKSKIN_MODELS_DIR="${VKSKIN_MODELS_DIR}")
gtest_discover_tests(vkskin_merge_cli_tests PROPERTIES LABELS cpu DISCOVERY_TIMEOUT 60)
