add_executable(vkskin_cpu_tests sampling_test.cpp skinning_test.cpp precision_test.cpp robustness_test.cpp singular_test.cpp coverage_test.cpp layers_test.cpp)
target_link_libraries(vkskin_cpu_tests PRIVATE vkskin_cpu GTest::gtest_main)
gtest_discover_tests(vkskin_cpu_tests PROPERTIES LABELS cpu)
