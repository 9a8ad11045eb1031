# SPDX-License-Identifier: MIT
add_executable(vkskin_model_tests skeleton_test.cpp clip_test.cpp mesh_test.cpp w1_test.cpp key_array_test.cpp layers_test.cpp text_test.cpp ids_test.cpp)
target_link_libraries(vkskin_model_tests PRIVATE vkskin_model GTest::gtest_main)
gtest_discover_tests(vkskin_model_tests PROPERTIES LABELS cpu)
