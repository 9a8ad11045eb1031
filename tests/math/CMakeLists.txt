# SPDX-License-Identifier: MIT
add_executable(vkskin_math_tests
  test_quat.cpp
  test_rotation.cpp
  test_curves.cpp
)
target_link_libraries(vkskin_math_tests PRIVATE vkskin_math GTest::gtest_main)
gtest_discover_tests(vkskin_math_tests PROPERTIES LABELS cpu)
