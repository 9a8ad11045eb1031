# SPDX-License-Identifier: MIT
# Compute shaders: GLSL 4.50 compiled to SPIR-V (Vulkan 1.2) at build time and embedded as
# uint32_t arrays in the library target vkskin_shaders (no shader files at run time).
set(VKSKIN_SHADERS sample pose compose compose_levels skin_matrices skin baseline_skin loop_probe agents cull ik)
# The snapshot renderer's shaders (src/render): FILE.STAGE is embedded as FILE_STAGE.
list(APPEND VKSKIN_SHADERS render_bounds)
set(VKSKIN_GRAPHICS_SHADERS render.vert render.frag grid.vert grid.frag)
set(spv_dir "${CMAKE_CURRENT_BINARY_DIR}/spv")
set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/include/shaders")
# glslangValidator 12 exits 0 when it cannot write -o, so the folder must exist first and each
# output is checked (check_spirv.cmake) after a stale copy was removed.
file(MAKE_DIRECTORY "${spv_dir}" "${gen_dir}")
file(GLOB shader_includes CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.glsl")

set(spv_files)
foreach(name ${VKSKIN_SHADERS})
  set(src "${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp")
  set(spv "${spv_dir}/${name}.spv")
  add_custom_command(
    OUTPUT "${spv}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${spv_dir}"
    COMMAND ${CMAKE_COMMAND} -E rm -f "${spv}"
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -I${CMAKE_CURRENT_SOURCE_DIR} -o "${spv}" "${src}"
    COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -P "${CMAKE_CURRENT_SOURCE_DIR}/check_spirv.cmake"
    DEPENDS "${src}" ${shader_includes} "${CMAKE_CURRENT_SOURCE_DIR}/check_spirv.cmake"
    COMMENT "glslangValidator ${name}.comp"
    VERBATIM)
  list(APPEND spv_files "${spv}")
endforeach()

# pose.comp and ik.comp again with 32-byte stores (shaderInt64; src/gpu/pipelines.cpp picks them).
foreach(name pose ik)
  set(spv "${spv_dir}/${name}_packed.spv")
  add_custom_command(
    OUTPUT "${spv}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${spv_dir}"
    COMMAND ${CMAKE_COMMAND} -E rm -f "${spv}"
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -DPACKED_WORLD_STORES -I${CMAKE_CURRENT_SOURCE_DIR} -o "${spv}"
            "${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp"
    COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -P "${CMAKE_CURRENT_SOURCE_DIR}/check_spirv.cmake"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp" ${shader_includes} "${CMAKE_CURRENT_SOURCE_DIR}/check_spirv.cmake"
    COMMENT "glslangValidator ${name}.comp -DPACKED_WORLD_STORES"
    VERBATIM)
  list(APPEND spv_files "${spv}")
  list(APPEND VKSKIN_SHADERS ${name}_packed)
endforeach()

foreach(file ${VKSKIN_GRAPHICS_SHADERS})
  string(REPLACE "." "_" name "${file}")
  set(src "${CMAKE_CURRENT_SOURCE_DIR}/${file}")
  set(spv "${spv_dir}/${name}.spv")
  add_custom_command(
    OUTPUT "${spv}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${spv_dir}"
    COMMAND ${CMAKE_COMMAND} -E rm -f "${spv}"
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -I${CMAKE_CURRENT_SOURCE_DIR} -o "${spv}" "${src}"
    COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -P "${CMAKE_CURRENT_SOURCE_DIR}/check_spirv.cmake"
    DEPENDS "${src}" ${shader_includes} "${CMAKE_CURRENT_SOURCE_DIR}/check_spirv.cmake"
    COMMENT "glslangValidator ${file}"
    VERBATIM)
  list(APPEND spv_files "${spv}")
  list(APPEND VKSKIN_SHADERS "${name}")
endforeach()

add_custom_command(
  OUTPUT "${gen_dir}/embedded.hpp" "${gen_dir}/embedded.cpp"
  COMMAND ${CMAKE_COMMAND} "-DNAMES=${VKSKIN_SHADERS}" "-DSPV_DIR=${spv_dir}" "-DOUT_DIR=${gen_dir}"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake"
  DEPENDS ${spv_files} "${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake"
  COMMENT "Embedding SPIR-V"
  VERBATIM)

add_library(vkskin_shaders STATIC "${gen_dir}/embedded.cpp" "${gen_dir}/embedded.hpp")
# Always static and linked privately: in a BUILD_SHARED_LIBS build each vkskin library that needs
# the SPIR-V carries a copy with hidden symbols, so nothing of it is exported from the .so files.
set_target_properties(vkskin_shaders PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(vkskin_shaders PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>")
