# SPDX-License-Identifier: MIT
# cmake --install: the libraries, the public headers (under include/vkskin/, with their paths under
# src/), vkskin/version.hpp, the vkskin tool, the CMake package (vkskinConfig.cmake, version file,
# targets) and vkskin.pc. docs/library.md says how a project uses them.
include(CMakePackageConfigHelpers)

# The public API: what a user's code includes, and what those headers include. Every other header
# (gpu/records.hpp, io/detail.hpp, app/*, ...) stays private to its library. scripts/test.sh
# compiles each installed header alone against the installed package, which fails when one of
# them includes a header that is not in this list.
set(VKSKIN_PUBLIC_HEADERS
  math/quat.hpp math/rotation.hpp math/curves.hpp
  model/error.hpp model/key_array.hpp model/skeleton.hpp model/clip.hpp model/mesh.hpp
  model/layers.hpp model/bounds.hpp model/w1.hpp model/ik.hpp
  cpu/reference.hpp cpu/layers.hpp cpu/bounds.hpp cpu/joint_worlds.hpp cpu/morph.hpp cpu/ik.hpp
  io/asset.hpp io/gltf_writer.hpp io/ik_file.hpp
  scene/scene.hpp scene/path.hpp scene/motion.hpp scene/locomotion.hpp scene/evaluate.hpp
  scene/crowd.hpp scene/build.hpp scene/limits.hpp)
if(VKSKIN_GPU)
  list(APPEND VKSKIN_PUBLIC_HEADERS
    vk/error.hpp vk/context.hpp vk/handles.hpp vk/buffer.hpp
    gpu/batch.hpp gpu/evaluator.hpp gpu/agents.hpp gpu/conformance.hpp
    render/camera.hpp render/renderer.hpp render/png.hpp)
endif()
foreach(header ${VKSKIN_PUBLIC_HEADERS})
  get_filename_component(dir "${header}" DIRECTORY)
  install(FILES "${PROJECT_SOURCE_DIR}/src/${header}" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/vkskin/${dir}")
endforeach()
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
foreach(lib vkskin_render vkskin_gpu vkskin_shaders vkskin_gpu_plan vkskin_vk vkskin_scene vkskin_io vkskin_cpu
            vkskin_model vkskin_math)
  if(lib IN_LIST installed_targets)
    string(APPEND pc_libs " -l${lib}")
  endif()
endforeach()
set(VKSKIN_PC_REQUIRES "glm")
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
