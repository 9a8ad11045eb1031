# SPDX-License-Identifier: MIT
add_executable(vkskin_io_tests
  gltf_test.cpp
  bvh_test.cpp
  malformed_test.cpp
  oracle_test.cpp
  strict_test.cpp
  quantization_test.cpp
  interpolation_test.cpp
  compressed_import_test.cpp
  morph_import_test.cpp
  gltf_writer_test.cpp
  error_code_test.cpp
)
target_link_libraries(vkskin_io_tests PRIVATE vkskin_io vkskin_cpu GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(vkskin_io_tests PRIVATE
  VKSKIN_MODELS_DIR="${VKSKIN_MODELS_DIR}"
  VKSKIN_SHARED_DIR="${VKSKIN_SHARED_DIR}"
  VKSKIN_ORACLE_DIR="${PROJECT_SOURCE_DIR}/data/oracle"
  VKSKIN_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus"
  VKSKIN_COMPRESSED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/compressed"
  VKSKIN_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
gtest_discover_tests(vkskin_io_tests PROPERTIES LABELS cpu)

# The compressed-geometry decoders against tests/io/compressed; the libraries' encoders make the
# synthetic streams, hence the direct link to meshoptimizer and Draco.
find_package(meshoptimizer CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
add_executable(vkskin_compression_tests compression_test.cpp)
target_link_libraries(vkskin_compression_tests PRIVATE
  vkskin_io GTest::gtest_main nlohmann_json::nlohmann_json glm::glm meshoptimizer::meshoptimizer draco::draco)
target_compile_definitions(vkskin_compression_tests PRIVATE
  VKSKIN_MODELS_DIR="${VKSKIN_MODELS_DIR}"
  VKSKIN_COMPRESSED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/compressed")
gtest_discover_tests(vkskin_compression_tests PROPERTIES LABELS cpu)
