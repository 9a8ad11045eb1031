# SPDX-License-Identifier: MIT
# What connects the loaded files to the GPU evaluator: a loaded io::Asset uploaded and evaluated on
# either backend, a scene::Scene resident on the GPU (its agents on the agent stage), and the
# GPU-vs-CPU conformance report of both. The CLI and the Python module are thin users of it.
add_library(vkskin_runtime scene_gpu.cpp evaluate.cpp compare.cpp)
target_link_libraries(vkskin_runtime PUBLIC vkskin_gpu vkskin_scene vkskin_io vkskin_cpu nlohmann_json::nlohmann_json)
