# SPDX-License-Identifier: MIT
add_executable(vkskin_cpu_tests sampling_test.cpp skinning_test.cpp precision_test.cpp robustness_test.cpp singular_test.cpp coverage_test.cpp layers_test.cpp morph_test.cpp)
target_link_libraries(vkskin_cpu_tests PRIVATE vkskin_cpu GTest::gtest_main)
gtest_discover_tests(vkskin_cpu_tests PROPERTIES LABELS cpu)
# Bounds and culling: reads the sample models, hence the io layer (CPU-only too).
add_executable(vkskin_bounds_tests bounds_test.cpp)
target_link_libraries(vkskin_bounds_tests PRIVATE vkskin_cpu vkskin_io GTest::gtest_main)
target_compile_definitions(vkskin_bounds_tests PRIVATE VKSKIN_MODELS_DIR="${VKSKIN_MODELS_DIR}")
gtest_discover_tests(vkskin_bounds_tests PROPERTIES LABELS cpu)
# Inverse kinematics (SPEC 13): the solvers and the request checks, against closed forms.
add_executable(vkskin_ik_tests ik_test.cpp)
target_link_libraries(vkskin_ik_tests PRIVATE vkskin_cpu GTest::gtest_main)
gtest_discover_tests(vkskin_ik_tests PROPERTIES LABELS cpu)
