# SPDX-License-Identifier: MIT
import numpy as np
import vkskin

model = vkskin.load_model("data/models/CesiumMan.glb")
times = np.linspace(0.0, 2.0, 8)                 # an instance table: 8 instances of clip 0
cpu = vkskin.evaluate_cpu(model, time=times)     # the double-precision CPU reference
gpu = vkskin.Gpu()                               # Vulkan compute on the first device
pose = gpu.evaluate(model, time=times)           # node_world (8, 22, 4, 4), positions[0] (8, 3273, 3)
error = np.abs(pose.positions[0] - cpu.positions[0]).max()
print(f"{model.file_name}: {len(times)} instances, GPU vs CPU max position error {error:.2e} m")
image = gpu.snapshot(model, time=1.0, out="CesiumMan.png")  # and an H x W x 4 uint8 array
