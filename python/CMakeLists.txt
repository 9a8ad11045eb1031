# SPDX-License-Identifier: MIT
# The vkskin Python module (docs/python.md): one translation unit over the static (position-
# independent) libraries, so the .so carries all of vkskin and needs only Vulkan and libstdc++.
# NO_EXTRAS: no LTO or strip (a cheap build); hidden visibility is set here instead.
pybind11_add_module(vkskin_python MODULE NO_EXTRAS vkskin.cpp)
set_target_properties(vkskin_python PROPERTIES
  OUTPUT_NAME vkskin
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python"
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  # A shared vkskin (BUILD_SHARED_LIBS) is found from <prefix>/lib/pythonX.Y/site-packages.
  INSTALL_RPATH "$ORIGIN/../..")
target_link_libraries(vkskin_python PRIVATE vkskin_runtime vkskin_render vkskin_gpu vkskin_scene vkskin_io vkskin_cpu)
# Only the module's init function is exported, not the static libraries' symbols.
target_link_options(vkskin_python PRIVATE "LINKER:--exclude-libs,ALL")
if(VKSKIN_INSTALL)
  install(TARGETS vkskin_python LIBRARY DESTINATION "${VKSKIN_PYTHON_INSTALL_DIR}")
endif()

if(VKSKIN_TESTS)
  # pytest (python/tests): the module against the CPU reference and against the vkskin tool's
  # JSON, and examples/python/quickstart.py as written. GPU tests run with the Khronos validation
  # layer and fail on any message.
  add_test(NAME python_tests
    COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests")
  set(python_test_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "PYTHONDONTWRITEBYTECODE=1"
    "VKSKIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(VKSKIN_TOOL)
    list(APPEND python_test_env "VKSKIN_EXE=$<TARGET_FILE:vkskin>")
  endif()
  set_tests_properties(python_tests PROPERTIES LABELS "gpu;python" ENVIRONMENT "${python_test_env}" TIMEOUT 300)
endif()
