# SPDX-License-Identifier: MIT
# cmake --install: the libraries, the public headers (include/vkskin/), vkskin/version.hpp, the vkskin tool, the CMake package (vkskinConfig.cmake, version file,
# targets) and vkskin.pc. docs/library.md says how a project uses them.
include(CMakePackageConfigHelpers)

# The public API is include/vkskin/ (what a user's code includes, and what those headers include);
# every header under src/ (gpu/records.hpp, io/detail.hpp, app/*, ...) stays private to its
# library. scripts/check_includes.sh keeps the boundary; scripts/test_package.sh compiles each
# installed header alone against the installed package.
set(excluded)
if(NOT VKSKIN_GPU)
  foreach(layer vk gpu runtime render)
    list(APPEND excluded PATTERN "${layer}" EXCLUDE)
  endforeach()
endif()
install(DIRECTORY "${PROJECT_SOURCE_DIR}/include/vkskin" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
  FILES_MATCHING PATTERN "*.hpp" ${excluded})
install(FILES "${PROJECT_BINARY_DIR}/generated/vkskin/version.hpp" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/vkskin")

# The libraries find each other, and the tool finds them, where they were installed.
set(installed_targets ${VKSKIN_LIBRARIES} vkskin_cpu_bundle)
if(VKSKIN_GPU)
  list(APPEND installed_targets vkskin_bundle)
  # The embedded SPIR-V (static, no headers): a static vkskin_gpu / vkskin_render links it; the
  # shared ones carry it inside.
  if(NOT BUILD_SHARED_LIBS)
    list(APPEND installed_targets vkskin_shaders)
  endif()
endif()
set_target_properties(${VKSKIN_LIBRARIES} PROPERTIES INSTALL_RPATH "$ORIGIN")
install(TARGETS ${installed_targets} EXPORT vkskinTargets
  ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
if(VKSKIN_TOOL)
  set_target_properties(vkskin PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS vkskin RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
endif()
install(FILES "${PROJECT_SOURCE_DIR}/LICENSE" DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/vkskin")

# The CMake package.
set(package_dir "${CMAKE_INSTALL_LIBDIR}/cmake/vkskin")
if(BUILD_SHARED_LIBS)
  set(VKSKIN_SHARED 1)
else()
  set(VKSKIN_SHARED 0)
endif()
if(VKSKIN_GPU)
  set(VKSKIN_GPU_FLAG 1)
else()
  set(VKSKIN_GPU_FLAG 0)
endif()
install(EXPORT vkskinTargets NAMESPACE vkskin:: DESTINATION "${package_dir}")
configure_package_config_file(cmake/vkskinConfig.cmake.in "${PROJECT_BINARY_DIR}/vkskinConfig.cmake"
  INSTALL_DESTINATION "${package_dir}")
# 0.x: a minor version may change the API.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/vkskinConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/vkskinConfig.cmake" "${PROJECT_BINARY_DIR}/vkskinConfigVersion.cmake"
  DESTINATION "${package_dir}")

# vkskin.pc: the same libraries in link order (a library before those it uses).
set(pc_libs)
foreach(lib vkskin_render vkskin_runtime vkskin_gpu vkskin_shaders vkskin_gpu_plan vkskin_vk vkskin_scene vkskin_io vkskin_cpu
            vkskin_model vkskin_math)
  if(lib IN_LIST installed_targets)
    string(APPEND pc_libs " -l${lib}")
  endif()
endforeach()
set(VKSKIN_PC_REQUIRES "glm nlohmann_json")
if(VKSKIN_GPU)
  string(APPEND VKSKIN_PC_REQUIRES " vulkan")
endif()
# Draco and meshoptimizer are the importers' private dependencies: needed on the link line of a
# static vkskin only.
if(BUILD_SHARED_LIBS)
  set(VKSKIN_PC_LIBS "${pc_libs}")
  set(VKSKIN_PC_LIBS_PRIVATE "-ldraco -lmeshoptimizer")
else()
  set(VKSKIN_PC_LIBS "${pc_libs} -ldraco -lmeshoptimizer")
  set(VKSKIN_PC_LIBS_PRIVATE "")
endif()
string(STRIP "${VKSKIN_PC_LIBS}" VKSKIN_PC_LIBS)
# Relocatable: the prefix is found from the .pc file's own place, so `cmake --install --prefix`
# and a moved install tree stay right.
file(RELATIVE_PATH VKSKIN_PC_TO_PREFIX "/root/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/root")
string(REGEX REPLACE "/$" "" VKSKIN_PC_TO_PREFIX "${VKSKIN_PC_TO_PREFIX}")
configure_file(cmake/vkskin.pc.in "${PROJECT_BINARY_DIR}/vkskin.pc" @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/vkskin.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
