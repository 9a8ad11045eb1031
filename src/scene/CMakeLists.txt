# SPDX-License-Identifier: MIT
# Scenes (SPEC 10): paths, speed profiles, locomotion, the scene file parser and the CPU reference
# of a scene. Loads its models through io; nothing below depends on it.
add_library(vkskin_scene
  path.cpp
  motion.cpp
  locomotion.cpp
  parse.cpp
  parse_character.cpp
  crowd.cpp
  evaluate.cpp
  build.cpp
  foot_lock.cpp
)
target_link_libraries(vkskin_scene
  PUBLIC vkskin_io vkskin_cpu vkskin_model vkskin_math
  PRIVATE nlohmann_json::nlohmann_json)
