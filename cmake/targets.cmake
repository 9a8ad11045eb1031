# SPDX-License-Identifier: MIT
# The library targets as a user links them. vkskin::cpu: the Vulkan-free layers (math, model, the
# CPU reference, the importers, scenes). vkskin::vkskin: everything (adds vk, gpu, runtime, render).
# Each layer library also has a namespaced name (vkskin::math ... vkskin::render; the CPU reference,
# vkskin_cpu, is vkskin::reference so that vkskin::cpu can name the set). The same names come from
# find_package(vkskin) (cmake/install.cmake) and from add_subdirectory (the aliases below).
set(VKSKIN_CPU_LIBRARIES vkskin_math vkskin_model vkskin_cpu vkskin_io vkskin_scene)
set(VKSKIN_LIBRARIES ${VKSKIN_CPU_LIBRARIES})
if(VKSKIN_GPU)
  list(APPEND VKSKIN_LIBRARIES vkskin_gpu_plan vkskin_vk vkskin_gpu vkskin_runtime vkskin_render)
endif()

foreach(lib ${VKSKIN_LIBRARIES})
  string(REGEX REPLACE "^vkskin_" "" name "${lib}")
  if(name STREQUAL "cpu")
    set(name reference)
  endif()
  # No export macros (shared libraries export everything, docs/library.md), so no <target>_EXPORTS
  # define either: static and shared builds compile the same objects (and share ccache entries).
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${name} DEFINE_SYMBOL "")
  add_library(vkskin::${name} ALIAS ${lib})
endforeach()

add_library(vkskin_cpu_bundle INTERFACE)
target_link_libraries(vkskin_cpu_bundle INTERFACE ${VKSKIN_CPU_LIBRARIES})
set_target_properties(vkskin_cpu_bundle PROPERTIES EXPORT_NAME cpu)
add_library(vkskin::cpu ALIAS vkskin_cpu_bundle)
if(VKSKIN_GPU)
  set_target_properties(vkskin_shaders PROPERTIES EXPORT_NAME shaders)
  add_library(vkskin_bundle INTERFACE)
  target_link_libraries(vkskin_bundle INTERFACE vkskin_cpu_bundle vkskin_vk vkskin_gpu vkskin_runtime vkskin_render)
  set_target_properties(vkskin_bundle PROPERTIES EXPORT_NAME vkskin)
  add_library(vkskin::vkskin ALIAS vkskin_bundle)
endif()
