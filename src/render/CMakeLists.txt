# SPDX-License-Identifier: MIT
# Snapshot renderer (SPEC 11): a Vulkan graphics pipeline drawing the evaluator's skinned output
# buffers headless, and the PNG encoder.
add_library(vkskin_render
  camera.cpp
  graphics.cpp
  targets.cpp
  renderer.cpp
  png.cpp
)
target_link_libraries(vkskin_render PUBLIC vkskin_gpu vkskin_vk PRIVATE vkskin_shaders)
