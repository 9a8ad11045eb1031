# SPDX-License-Identifier: MIT
# Scenes, snapshots and the quickstart example: scene frames against the tool's `eval SCENE
# --frame N` JSON (CPU and GPU) and against each other; pictures byte for byte against
# `vkskin snapshot`, and the numpy image against the pixels of that PNG.
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import vkskin
from conftest import MODELS, SCENES, SOURCE_DIR, decode_png, matrix, run_tool, tool_json

SCENE = SCENES / "fox_paths.json"
FRAME = 40
AGENTS = (1, 3)  # the CPU test's range; the GPU tests run every agent (one GpuScene for all of them)


def compare_agents(frame, doc, rtol, agents):
    assert frame.frame == doc["frame"] == FRAME and frame.time == pytest.approx(doc["time"], rel=1e-12)
    assert [a.agent for a in frame.agents] == [a["agent"] for a in doc["agents"]] == list(agents)
    for got, want in zip(frame.agents, doc["agents"]):
        np.testing.assert_allclose(got.world, matrix(want["world"]), rtol=rtol, atol=1e-12)
        for key in ("distance", "speed", "phase"):
            assert getattr(got, key) == pytest.approx(want[key], rel=rtol, abs=1e-12), key
        assert got.weight_names == list(want["weights"].keys())
        np.testing.assert_allclose(got.weights, list(want["weights"].values()), rtol=rtol, atol=1e-12)
        np.testing.assert_allclose(got.node_world, np.stack([matrix(n["world"]) for n in want["nodes"]]),
                                   rtol=rtol, atol=1e-12)
        assert len(got.positions) == len(want["primitives"])
        for k, entry in enumerate(want["primitives"]):
            np.testing.assert_allclose(got.positions[k], np.array(entry["positions"]).reshape(-1, 3), rtol=rtol, atol=1e-12)
            if entry["normals"] is None:
                assert got.normals[k] is None
            else:
                np.testing.assert_allclose(got.normals[k], np.array(entry["normals"]).reshape(-1, 3), rtol=rtol, atol=1e-12)
            if entry.get("morph_weights"):
                np.testing.assert_allclose(got.morph_weights[k], entry["morph_weights"], rtol=rtol, atol=1e-12)
            else:
                assert got.morph_weights[k] is None
        # SPEC 13's foot locks, legs in order.
        assert [f["joint"] for f in got.feet] == [f["joint"] for f in want.get("feet", [])]
        for f, w in zip(got.feet, want.get("feet", [])):
            assert f["locked"] == w["locked"] and f["weight"] == pytest.approx(w["weight"], rel=rtol, abs=1e-12)


def tool_scene(backend):
    if backend == "gpu":
        return tool_json("eval", SCENE, "--frame", FRAME, "--backend", "gpu", "--validate")
    return tool_json("eval", SCENE, "--frame", FRAME, "--agents", f"{AGENTS[0]}:{AGENTS[1]}", "--backend", "cpu")


def test_scene_cpu_equals_tool_json():
    scene = vkskin.load_scene(SCENE)
    assert scene.agent_count == 4 and scene.fps == 30 and set(scene.agent_models) == {"Fox.glb"}
    compare_agents(vkskin.evaluate_scene_cpu(scene, FRAME, agents=AGENTS), tool_scene("cpu"), 1e-8, range(*AGENTS))


def test_scene_gpu_equals_tool_json_and_cpu(gpu):
    scene = vkskin.load_scene(SCENE)
    frame = gpu.evaluate_scene(scene, FRAME)
    compare_agents(frame, tool_scene("gpu"), 1e-7, range(4))
    cpu = vkskin.evaluate_scene_cpu(scene, FRAME)
    model = vkskin.load_model(MODELS / "Fox.glb")
    for g, c in zip(frame.agents, cpu.agents):
        assert g.distance == pytest.approx(c.distance, abs=1e-5 * (1 + c.distance))
        assert g.speed > 0.1 and g.speed == pytest.approx(c.speed, abs=1e-5 * (1 + c.speed))
        assert np.abs(g.weights - c.weights).max() <= 1e-5
        scale = np.linalg.norm(c.world[:3, 0])  # the character's scale
        assert np.abs(g.node_world - c.node_world).max() <= 1e-5 * (1 + np.abs(c.node_world[:, :3, 3]).max())
        for k, prim in enumerate(model.primitives):
            tolerance = 2e-5 * prim["bbox_diagonal"] * scale + 4e-7 * np.linalg.norm(c.positions[k], axis=1, keepdims=True)
            assert np.all(np.abs(g.positions[k] - c.positions[k]) <= tolerance)
    # Frames out of order run too (GpuScene reaches any frame), and agree with the tool again.
    gpu.evaluate_scene(scene, 3)
    compare_agents(gpu.evaluate_scene(scene, FRAME), tool_scene("gpu"), 1e-7, range(4))
    # A range of agents runs on its own GpuScene; the same numbers.
    part = gpu.evaluate_scene(scene, FRAME, agents=(2, 4))
    assert [a.agent for a in part.agents] == [2, 3]
    for a, b in zip(part.agents, frame.agents[2:]):
        np.testing.assert_allclose(a.positions[0], b.positions[0], rtol=0, atol=1e-6)


def write_morph_scene(folder):
    """Two CesiumManMorph agents walking (its weights channel rides the walk), one with an
    additive layer: the scene's blend decides the weights."""
    scene = {
        "format": "vkskin-scene/1", "fps": 30,
        "characters": {"man": {"model": os.path.relpath(MODELS / "CesiumManMorph.glb", folder), "forward": [0, 0, 1],
                               "locomotion": [{"clip": 0, "speed": 1.2}]}},
        "agents": [
            {"character": "man", "phase": 0.2, "path": {"type": "polyline", "points": [[0, 0, 0], [0, 0, 6]]},
             "speed": {"cruise": 1.2, "ease_in": 0.1, "ease_out": 0.5}},
            {"character": "man", "phase": 0.7, "path": {"type": "polyline", "points": [[2, 0, 0], [2, 0, 6]]},
             "speed": {"cruise": 0.6, "ease_in": 0.2, "ease_out": 0.5},
             "layers": [{"clip": 0, "weight": 0.5, "mode": "additive", "speed": 1.5, "wrap": "loop"}]},
        ],
    }
    path = pathlib.Path(folder) / "morph_scene.json"
    path.write_text(json.dumps(scene))
    return path


def test_morphed_scene_on_both_backends(gpu, tmp_path):
    path = write_morph_scene(tmp_path)
    scene = vkskin.load_scene(path)
    for frame_index in (5, 23):
        cpu = vkskin.evaluate_scene_cpu(scene, frame_index)
        doc = json.loads(run_tool("eval", path, "--frame", frame_index, "--backend", "cpu"))
        for got, want in zip(cpu.agents, doc["agents"]):
            np.testing.assert_allclose(got.morph_weights[0], want["primitives"][0]["morph_weights"], rtol=1e-12, atol=0)
        frame = gpu.evaluate_scene(scene, frame_index)
        for g, c in zip(frame.agents, cpu.agents):
            assert np.abs(g.morph_weights[0] - c.morph_weights[0]).max() <= 1e-6
            assert np.abs(g.positions[0] - c.positions[0]).max() <= 1e-4
        assert np.abs(cpu.agents[0].morph_weights[0] - cpu.agents[1].morph_weights[0]).max() > 1e-3


def test_scene_errors():
    scene = vkskin.load_scene(SCENE)
    with pytest.raises(vkskin.Error) as err:
        vkskin.evaluate_scene_cpu(scene, 0, agents=(3, 9))
    assert err.value.code == "invalid_argument"
    with pytest.raises(vkskin.Error) as err:
        vkskin.evaluate_scene_cpu(scene, 1 << 40)
    assert "fox_paths.json" in str(err.value)


def test_model_snapshot_equals_tool_png(gpu, tmp_path):
    model = vkskin.load_model(MODELS / "CesiumMan.glb")
    out = tmp_path / "py.png"
    image = gpu.snapshot(model, time=0.5, size=(160, 120), out=out)
    run_tool("snapshot", MODELS / "CesiumMan.glb", "--time", "0.5", "--size", "160x120", "--out", tmp_path / "tool.png",
             "--validate")
    assert out.read_bytes() == (tmp_path / "tool.png").read_bytes()
    assert image.shape == (120, 160, 4) and image.dtype == np.uint8
    assert np.array_equal(image, decode_png(out.read_bytes()))
    # The character is in the picture: pixels differ from the background's colour.
    assert (np.abs(image[..., :3].astype(int) - image[0, 0, :3]).sum(axis=2) > 60).sum() > 200
    camera = gpu.snapshot(model, time=0.5, size=(160, 120), camera=((0, 1, 6), (0, 1, 0)))
    assert not np.array_equal(camera, image)


def test_scene_snapshot_matches_tool_png(gpu, tmp_path):
    """The module draws a scene from the GPU agent stage (as `vkskin scene` runs it), the tool's
    snapshot from layered instances posed by the CPU's agent frames: equal up to float rounding,
    i.e. a few edge pixels (docs/python.md)."""
    scene = vkskin.load_scene(SCENE)
    image = gpu.snapshot_scene(scene, FRAME, size=(160, 96), out=tmp_path / "py.png")
    run_tool("snapshot", SCENE, "--frame", FRAME, "--size", "160x96", "--out", tmp_path / "tool.png", "--validate")
    assert np.array_equal(image, decode_png((tmp_path / "py.png").read_bytes()))
    tool = decode_png((tmp_path / "tool.png").read_bytes())
    differ = np.abs(image.astype(int) - tool).max(axis=2) > 0
    assert differ.sum() <= 0.001 * differ.size, differ.sum()
    agents = (np.abs(tool[..., :3].astype(int) - tool[0, 0, :3]).sum(axis=2) > 60).sum()
    assert agents > 100  # the foxes are in the picture


def test_quickstart_runs_as_written(tmp_path):
    """examples/python/quickstart.py, the README's Python example, exactly as it is, from a folder
    where its relative model path resolves (data/ is a link to the checkout's)."""
    example = SOURCE_DIR / "examples" / "python" / "quickstart.py"
    (tmp_path / "data").symlink_to(SOURCE_DIR / "data")
    run = subprocess.run([sys.executable, str(example)], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         env={**os.environ, "VK_INSTANCE_LAYERS": "VK_LAYER_KHRONOS_validation"})
    assert run.returncode == 0, run.stderr
    assert "Validation" not in run.stderr and "VUID" not in run.stdout + run.stderr
    lines = run.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("CesiumMan.glb: 8 instances, GPU vs CPU max position error "), lines
    error = float(lines[0].rsplit(" ", 2)[1])
    diagonal = vkskin.load_model(MODELS / "CesiumMan.glb").primitives[0]["bbox_diagonal"]
    assert 0 < error <= 2e-5 * diagonal + 4e-7 * 2.0  # SPEC 6 (CesiumMan stays within 2 m of the origin)
    png = tmp_path / "CesiumMan.png"
    header = png.read_bytes()[:24]  # signature, then IHDR: width, height
    assert header[:8] == b"\x89PNG\r\n\x1a\n" and header[16:24] == (1280).to_bytes(4, "big") + (720).to_bytes(4, "big")
