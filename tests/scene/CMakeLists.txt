# SPDX-License-Identifier: MIT
add_executable(vkskin_scene_tests
  path_test.cpp
  motion_test.cpp
  locomotion_test.cpp
  parse_test.cpp
  oracle_test.cpp
  drift_test.cpp
  build_test.cpp
  limits_test.cpp
  foot_lock_test.cpp
)
target_link_libraries(vkskin_scene_tests PRIVATE vkskin_scene GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(vkskin_scene_tests PRIVATE
  VKSKIN_MODELS_DIR="${VKSKIN_MODELS_DIR}"
  VKSKIN_ORACLE_DIR="${PROJECT_SOURCE_DIR}/data/oracle"
  VKSKIN_SCENES_DIR="${PROJECT_SOURCE_DIR}/data/scenes")
gtest_discover_tests(vkskin_scene_tests PROPERTIES LABELS cpu)
