# SPDX-License-Identifier: MIT
# The GPU evaluator's frame planner, without a device (and without Vulkan: it builds and runs in
# the VKSKIN_GPU=OFF sanitizer run).
add_executable(vkskin_gpu_plan_tests frame_plan_test.cpp layer_plan_test.cpp)
target_link_libraries(vkskin_gpu_plan_tests PRIVATE vkskin_gpu_plan GTest::gtest_main)
gtest_discover_tests(vkskin_gpu_plan_tests PROPERTIES LABELS cpu)
