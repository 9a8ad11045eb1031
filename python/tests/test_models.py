# SPDX-License-Identifier: MIT
# Models: the module's CPU results against the vkskin tool's `eval --backend cpu` JSON, its GPU
# results against `eval --backend gpu` and against the CPU reference (SPEC 6), instance tables,
# world transforms, and errors with the tool's text.
import math

import numpy as np
import pytest

import vkskin
from conftest import MODELS, matrix, tool_error, tool_json

# (file, clip as the module takes it, clip as the tool takes it, time): small models of data/models.
CASES = [
    ("CesiumMan.glb", None, None, 0.5),
    ("Fox.glb", "Run", "Run", 0.3),
    ("RiggedSimple.glb", 0, "0", 1.25),
    ("01_01.bvh", None, None, 0.4),
]


def tool_eval(file, clip, time, backend):
    args = ["eval", MODELS / file, "--time", repr(time), "--backend", backend]
    if clip is not None:
        args += ["--clip", clip]
    if backend == "gpu":
        args.append("--validate")
    return tool_json(*args)


def compare_with_json(model, pose, doc, rtol):
    """pose (one instance) against SPEC 4's eval object, within rtol of each number."""
    assert pose.node_world.shape == (1, model.node_count, 4, 4)
    assert [n["name"] for n in doc["nodes"]] == model.node_names
    expected = np.stack([matrix(n["world"]) for n in doc["nodes"]])
    np.testing.assert_allclose(pose.node_world[0], expected, rtol=rtol, atol=1e-12)
    assert len(doc["primitives"]) == len(model.primitives) == len(pose.positions)
    for k, (entry, prim) in enumerate(zip(doc["primitives"], model.primitives)):
        for key in ("node", "mesh", "primitive", "skin", "vertex_count"):
            assert entry[key] == prim[key], (k, key)
        positions = np.array(entry["positions"]).reshape(-1, 3)
        np.testing.assert_allclose(pose.positions[k][0], positions, rtol=rtol, atol=1e-12)
        if entry["normals"] is None:
            assert pose.normals[k] is None
        else:
            np.testing.assert_allclose(pose.normals[k][0], np.array(entry["normals"]).reshape(-1, 3), rtol=rtol, atol=1e-12)


@pytest.mark.parametrize("file,clip,tool_clip,time", CASES)
def test_cpu_equals_tool_json(file, clip, tool_clip, time):
    model = vkskin.load_model(MODELS / file)
    pose = vkskin.evaluate_cpu(model, time=time, clip=clip)
    # The tool prints %.9g of the same doubles.
    compare_with_json(model, pose, tool_eval(file, tool_clip, time, "cpu"), rtol=1e-8)


# RiggedSimple on the CPU only: each tool run with validation costs a Vulkan instance.
@pytest.mark.parametrize("file,clip,tool_clip,time", [c for c in CASES if c[0] != "RiggedSimple.glb"])
def test_gpu_equals_tool_json(gpu, file, clip, tool_clip, time):
    model = vkskin.load_model(MODELS / file)
    pose = gpu.evaluate(model, time=time, clip=clip)
    # The same float32 results: %.9g prints a float exactly.
    compare_with_json(model, pose, tool_eval(file, tool_clip, time, "gpu"), rtol=1e-7)
    assert pose.node_world.dtype == np.float64
    assert np.array_equal(pose.node_world, pose.node_world.astype(np.float32).astype(np.float64))


def rotation_y(angle, translation):
    c, s = math.cos(angle), math.sin(angle)
    w = np.eye(4)
    w[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    w[:3, 3] = translation
    return w


def fox_table(model):
    n = 6
    times = np.array([0.0, 0.37, -0.5, 1.1, 2.9, 40.0])  # before the start and past the end clamp
    clips = np.array([0, 1, 2, -1, 2, 1]) if len(model.clip_names) == 3 else np.array([0, 0, -1, 0, -1, 0])
    worlds = np.stack([rotation_y(0.7 * i, [100.0 * i, 0.5 * i, -30.0]) for i in range(n)])
    return times, clips, worlds


@pytest.mark.parametrize("file", ["Fox.glb", "CesiumMan.glb"])
def test_gpu_instance_table_within_spec6(gpu, file):
    model = vkskin.load_model(MODELS / file)
    times, clips, worlds = fox_table(model)
    cpu = vkskin.evaluate_cpu(model, time=times, clip=clips, world=worlds)
    gpu_pose = gpu.evaluate(model, time=times, clip=clips, world=worlds)
    assert cpu.instance_count == gpu_pose.instance_count == len(times)
    for i in range(len(times)):
        # SPEC 6: joints within 1e-5 (1 + the largest |translation| of the pose).
        largest = np.abs(cpu.node_world[i][:, :3, 3]).max()
        assert np.abs(gpu_pose.node_world[i] - cpu.node_world[i]).max() <= 1e-5 * (1 + largest)
    for k, prim in enumerate(model.primitives):
        p_cpu, p_gpu = cpu.positions[k], gpu_pose.positions[k]
        assert p_cpu.shape == p_gpu.shape == (len(times), prim["vertex_count"], 3)
        tolerance = 2e-5 * prim["bbox_diagonal"] + 4e-7 * np.linalg.norm(p_cpu, axis=2, keepdims=True)
        assert np.all(np.abs(p_gpu - p_cpu) <= tolerance)
        assert (gpu_pose.normals[k] is None) == (cpu.normals[k] is None) == (not prim["has_normals"])
        if prim["has_normals"]:
            assert np.abs(gpu_pose.normals[k] - cpu.normals[k]).max() <= 1e-4
    # The instances really differ (a table is not one pose repeated).
    assert np.abs(cpu.positions[0][1] - cpu.positions[0][2]).max() > 1.0


def test_instance_table_rows_are_single_evaluations():
    model = vkskin.load_model(MODELS / "Fox.glb")
    times, clips, worlds = fox_table(model)
    table = vkskin.evaluate_cpu(model, time=times, clip=clips, world=worlds)
    for i in range(len(times)):
        one = vkskin.evaluate_cpu(model, time=float(times[i]), clip=int(clips[i]), world=worlds[i])
        assert np.array_equal(table.node_world[i], one.node_world[0])
        assert np.array_equal(table.positions[0][i], one.positions[0][0])
    # Scalars broadcast: one clip for every time.
    broadcast = vkskin.evaluate_cpu(model, time=times, clip="Walk")
    walk = model.clip_names.index("Walk")
    assert np.array_equal(broadcast.positions[0][3], vkskin.evaluate_cpu(model, time=times[3], clip=walk).positions[0][0])


def test_world_transform_is_applied_as_numpy_matrices():
    model = vkskin.load_model(MODELS / "CesiumMan.glb")
    w = rotation_y(1.1, [3.0, -2.0, 250.0])
    base = vkskin.evaluate_cpu(model, time=0.6)
    moved = vkskin.evaluate_cpu(model, time=0.6, world=w)
    # node_world[n, k] is row-major: world @ node_world, and m @ [x, y, z, 1] moves a point.
    np.testing.assert_allclose(moved.node_world[0], w @ base.node_world[0], rtol=1e-12, atol=1e-9)
    expected = base.positions[0][0] @ w[:3, :3].T + w[:3, 3]
    # Not exact: the stored float32 weights sum to 1 within ~1e-7, which a move of 250 m shows.
    np.testing.assert_allclose(moved.positions[0][0], expected, rtol=0, atol=2e-7 * np.linalg.norm(w[:3, 3]))
    np.testing.assert_allclose(moved.normals[0][0], base.normals[0][0] @ w[:3, :3].T, atol=1e-12)
    root = model.node_names.index(model.node_names[0])
    np.testing.assert_allclose(moved.node_world[0][root][:3, 3], (w @ base.node_world[0][root])[:3, 3])


def test_rest_pose_and_clip_names():
    model = vkskin.load_model(MODELS / "Fox.glb")
    assert model.clip_names == ["Survey", "Walk", "Run"]
    assert len(model.clip_durations) == 3 and all(d > 0 for d in model.clip_durations)
    rest = vkskin.evaluate_cpu(model, time=[0.0, 0.8], clip=-1)
    assert np.array_equal(rest.positions[0][0], rest.positions[0][1])  # the rest pose has no time
    run = vkskin.evaluate_cpu(model, time=0.8, clip="Run")
    assert np.array_equal(run.positions[0][0], vkskin.evaluate_cpu(model, time=0.8, clip=2).positions[0][0])
    assert np.abs(run.positions[0][0] - rest.positions[0][1]).max() > 1.0


def test_errors_carry_the_tool_text():
    missing = MODELS / "no_such_model.glb"
    with pytest.raises(vkskin.Error) as err:
        vkskin.load_model(missing)
    assert err.value.code == "io"
    assert str(err.value) == tool_error("eval", missing, "--time", "0", "--backend", "cpu")
    assert str(err.value) == f"{err.value.item}: {err.value.problem}"
    corpus = MODELS.parent.parent / "tests" / "io" / "corpus"
    for name in ("bad_magic.glb", "accessor_oob.gltf"):
        with pytest.raises(vkskin.Error) as err:
            vkskin.load_model(corpus / name)
        assert err.value.code == "format"
        assert str(err.value) == tool_error("eval", corpus / name, "--time", "0", "--backend", "cpu")
    assert issubclass(vkskin.Error, RuntimeError) and issubclass(vkskin.VulkanError, vkskin.Error)


@pytest.mark.parametrize("kwargs,item", [
    ({"clip": 7}, "CesiumMan.glb: clip 7"),
    ({"clip": "Dance"}, "CesiumMan.glb: clip 'Dance'"),
    ({"time": float("nan")}, "time[0]"),
    ({"time": [0.0, 1.0], "clip": [0, 0, 0]}, "time"),
    ({"world": np.zeros((4, 4))}, "world[0]"),
    ({"world": np.full((4, 4), np.inf)}, "world[0]"),
    ({"world": np.eye(3)}, "world"),
])
def test_bad_arguments_raise(kwargs, item):
    model = vkskin.load_model(MODELS / "CesiumMan.glb")
    with pytest.raises(vkskin.Error) as err:
        vkskin.evaluate_cpu(model, **kwargs)
    assert err.value.code == "invalid_argument"
    assert err.value.item == item
