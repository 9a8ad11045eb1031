# SPDX-License-Identifier: MIT
# Layer stacks (SPEC 9), IK requests (SPEC 13), morph weights (SPEC 14) and tangents through the
# module, against the vkskin tool's `eval --layer / --ik` JSON and the CPU reference; and the GIL
# released while the work runs.
import json
import sys
import threading

import numpy as np
import pytest

import vkskin
from conftest import MODELS, SOURCE_DIR, tool_json
from test_models import compare_with_json

FOX_STACK_CLI = ["Walk@0.3*0.7", "Run@0.5*0.3", "Survey@2.9*0.5+additive~b_Spine01_02"]
FOX_STACK = [
    {"clip": "Walk", "time": 0.3, "weight": 0.7},
    {"clip": "Run", "time": 0.5, "weight": 0.3},
    {"clip": "Survey", "time": 2.9, "weight": 0.5, "mode": "additive", "mask": "b_Spine01_02"},
]
IK_DIR = SOURCE_DIR / "data" / "oracle" / "ik" / "requests"


def tool_layers(backend):
    args = ["eval", MODELS / "Fox.glb", "--time", "0.3", "--backend", backend]
    for spec in FOX_STACK_CLI:
        args += ["--layer", spec]
    if backend == "gpu":
        args.append("--validate")
    return tool_json(*args)


def test_cpu_layer_stack_equals_tool_json():
    model = vkskin.load_model(MODELS / "Fox.glb")
    pose = vkskin.evaluate_cpu(model, time=0.3, layers=FOX_STACK)
    compare_with_json(model, pose, tool_layers("cpu"), rtol=1e-8)
    # The stack really blends: it is neither of its clips alone.
    walk = vkskin.evaluate_cpu(model, time=0.3, clip="Walk")
    assert np.abs(pose.positions[0] - walk.positions[0]).max() > 0.5


def test_gpu_layer_stack_equals_tool_json(gpu):
    model = vkskin.load_model(MODELS / "Fox.glb")
    pose = gpu.evaluate(model, time=0.3, layers=FOX_STACK)
    compare_with_json(model, pose, tool_layers("gpu"), rtol=1e-7)


def test_layer_time_defaults_to_each_instance_time(gpu):
    model = vkskin.load_model(MODELS / "Fox.glb")
    times = np.array([0.1, 0.45, 0.8])
    stack = [{"clip": "Walk", "weight": 0.6}, {"clip": "Run", "time": 0.25, "weight": 0.4}]
    for evaluate, exact in ((vkskin.evaluate_cpu, True), (gpu.evaluate, True)):
        table = evaluate(model, time=times, layers=stack)
        for i, t in enumerate(times):
            one = evaluate(model, time=0.0, layers=[dict(stack[0], time=float(t)), stack[1]])
            assert np.array_equal(table.positions[0][i], one.positions[0][0]) == exact
    assert np.abs(table.positions[0][0] - table.positions[0][2]).max() > 0.5


def test_one_full_layer_is_the_clip_and_a_zero_mask_the_rest_pose():
    model = vkskin.load_model(MODELS / "Fox.glb")
    run = vkskin.evaluate_cpu(model, time=0.4, clip="Run")
    one = vkskin.evaluate_cpu(model, time=0.4, layers=[{"clip": 2}])
    assert np.array_equal(one.node_world, run.node_world)  # SPEC 9: bit for bit
    root = model.node_names[int(np.argmin(model.joint_of_node))]
    masked = vkskin.evaluate_cpu(model, time=0.4, layers=[{"clip": "Run", "mask": {root: 0.0}}])
    rest = vkskin.evaluate_cpu(model, time=0.4, clip=-1)
    np.testing.assert_allclose(masked.node_world, rest.node_world, rtol=0, atol=1e-12)


@pytest.mark.parametrize("layers,item", [
    ([{"clip": "Walk", "wieght": 0.5}], "Fox.glb: layers[0]: wieght"),
    ([{"clip": "Dance"}], "Fox.glb: layers[0]: clip"),
    ([{"clip": 9}], "Fox.glb: layers[0]: clip"),
    ([{"time": 0.1}], "Fox.glb: layers[0]: clip"),
    ([{"clip": "Walk", "weight": 1.5}], "Fox.glb: layers[0]"),
    ([{"clip": "Walk", "weight": float("nan")}], "Fox.glb: layers[0]: weight"),
    ([{"clip": "Walk", "mask": "no_such_joint"}], "Fox.glb: layers[0]: mask"),
    ([{"clip": "Walk", "mode": "multiply"}], "Fox.glb: layers[0]: mode"),
    ([{"clip": "Walk", "reference": {"clip": "Run"}}], "Fox.glb: layers[0]"),
    ([{"clip": "Walk"}] * 9, "layers"),
    ("Walk@0.3", "layers"),
])
def test_bad_layers_raise(layers, item):
    model = vkskin.load_model(MODELS / "Fox.glb")
    with pytest.raises(vkskin.Error) as err:
        vkskin.evaluate_cpu(model, time=0.3, layers=layers)
    assert err.value.item.startswith(item), (err.value.item, str(err.value))
    assert err.value.code == ("limit" if len(layers) == 9 else "invalid_argument")
    with pytest.raises(vkskin.Error):
        vkskin.evaluate_cpu(model, time=0.3, clip="Walk", layers=[{"clip": "Run"}])


IK_CASES = ["fox_front_soften05.json", "fox_head_aim_offset_pole.json", "fox_hind_far.json"]


def tool_ik(request, backend):
    args = ["eval", MODELS / "Fox.glb", "--clip", "Walk", "--time", "0.3", "--backend", backend, "--ik",
            IK_DIR / request]
    if backend == "gpu":
        args.append("--validate")
    return tool_json(*args)


@pytest.mark.parametrize("request_file", IK_CASES)
def test_ik_equals_tool_json_on_both_backends(gpu, request_file):
    model = vkskin.load_model(MODELS / "Fox.glb")
    requests = json.loads((IK_DIR / request_file).read_text())["ik"]
    for backend, evaluate, rtol in (("cpu", vkskin.evaluate_cpu, 1e-8), ("gpu", gpu.evaluate, 1e-7)):
        doc = tool_ik(request_file, backend)
        as_dicts = evaluate(model, time=0.3, clip="Walk", ik=requests)
        as_file = evaluate(model, time=0.3, clip="Walk", ik=IK_DIR / request_file)
        compare_with_json(model, as_dicts, doc, rtol=rtol)
        assert np.array_equal(as_dicts.node_world, as_file.node_world)
        assert as_dicts.ik_reached.shape == (1, len(requests))
        assert as_dicts.ik_reached[0].tolist() == [r["reached"] for r in doc["ik"]]
    plain = vkskin.evaluate_cpu(model, time=0.3, clip="Walk")
    assert plain.ik_reached is None
    assert np.abs(plain.node_world - as_dicts.node_world).max() > 1e-3  # the requests moved joints


def test_ik_targets_follow_the_instance_world():
    model = vkskin.load_model(MODELS / "Fox.glb")
    requests = json.loads((IK_DIR / "fox_front_soften05.json").read_text())["ik"]
    w = np.eye(4)
    w[:3, 3] = [40.0, 0.0, -12.0]
    moved_requests = [dict(r, target=(np.array(r["target"]) + w[:3, 3]).tolist()) for r in requests]
    base = vkskin.evaluate_cpu(model, time=0.3, clip="Walk", ik=requests)
    moved = vkskin.evaluate_cpu(model, time=0.3, clip="Walk", world=w, ik=moved_requests)
    np.testing.assert_allclose(moved.node_world[0], w @ base.node_world[0], rtol=0, atol=1e-9)


@pytest.mark.parametrize("ik,item", [
    ([{"type": "two_bone", "start": "b_LeftUpperArm_09", "mid": "b_LeftForeArm_010", "end": "no_joint",
       "target": [0, 0, 0]}], "Fox.glb: ik request 0: end"),
    ([{"type": "aim", "joint": "b_Head_05", "target": [0, 0, 0], "weight": 2}], "Fox.glb: ik request 0: weight"),
    ([{"type": "aim", "joint": "b_Head_05", "target": [0, float("nan"), 0]}], "Fox.glb: ik"),
    ({"type": "aim"}, "ik"),
])
def test_bad_ik_raises(ik, item):
    model = vkskin.load_model(MODELS / "Fox.glb")
    with pytest.raises(vkskin.Error) as err:
        vkskin.evaluate_cpu(model, time=0.3, ik=ik)
    assert err.value.item.startswith(item), (err.value.item, str(err.value))
    assert "At:" not in str(err.value)  # no Python traceback in the message


def test_a_missing_ik_file_is_an_io_error():
    model = vkskin.load_model(MODELS / "Fox.glb")
    with pytest.raises(vkskin.Error) as err:
        vkskin.evaluate_cpu(model, time=0.3, ik=IK_DIR / "no_such_request.json")
    assert err.value.code == "io" and err.value.item == "no_such_request.json"


def test_morph_weights_and_tangents_on_both_backends(gpu):
    model = vkskin.load_model(MODELS / "AnimatedMorphCube.glb")
    times = np.array([0.0, 0.5, 1.3])
    cpu = vkskin.evaluate_cpu(model, time=times)
    gpu_pose = gpu.evaluate(model, time=times)
    for k, prim in enumerate(model.primitives):
        doc = tool_json("eval", MODELS / "AnimatedMorphCube.glb", "--time", "0.5", "--backend", "cpu")
        weights = cpu.morph_weights[k]
        assert weights.shape == (len(times), len(doc["primitives"][k]["morph_weights"]))
        np.testing.assert_allclose(weights[1], doc["primitives"][k]["morph_weights"], rtol=1e-12, atol=0)
        assert np.array_equal(gpu_pose.morph_weights[k], weights)
        assert np.abs(weights[0] - weights[1]).max() > 0.1  # the channel moves
        # The GPU morphs with the same weights: positions within SPEC 6.
        tolerance = 2e-5 * prim["bbox_diagonal"] + 4e-7 * np.linalg.norm(cpu.positions[k], axis=2, keepdims=True)
        assert np.all(np.abs(gpu_pose.positions[k] - cpu.positions[k]) <= tolerance)
        t_cpu, t_gpu = cpu.tangents[k], gpu_pose.tangents[k]
        assert t_cpu.shape == t_gpu.shape == (len(times), prim["vertex_count"], 4)
        np.testing.assert_allclose(np.linalg.norm(t_cpu[..., :3], axis=2), 1.0, atol=1e-12)
        assert set(np.unique(t_cpu[..., 3])) <= {-1.0, 1.0}
        assert np.array_equal(t_cpu[..., 3], t_gpu[..., 3])
        assert np.abs(t_gpu[..., :3] - t_cpu[..., :3]).max() <= 1e-4
    fox = vkskin.evaluate_cpu(vkskin.load_model(MODELS / "Fox.glb"), time=0.2)
    assert fox.morph_weights == [None] and fox.tangents == [None]


def call_releases_the_gil(call):
    """True when another Python thread runs while `call` is inside the module. With a switch
    interval of 1000 s the GIL only changes hands when C code lets it go: the worker reads the
    counter right before and right after the call, so the count moves only if the call released it."""
    counter = [0]
    done = threading.Event()
    seen = {}

    def worker():
        before = counter[0]
        call()
        seen["moved"] = counter[0] - before
        done.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        thread = threading.Thread(target=worker)
        thread.start()
        while not done.wait(0.0002):
            counter[0] += 1
        thread.join()
    finally:
        sys.setswitchinterval(interval)
    return seen["moved"] > 0


def test_the_gil_is_released_during_evaluation(gpu):
    model = vkskin.load_model(MODELS / "Fox.glb")
    times = np.linspace(0.0, 2.0, 400)
    assert call_releases_the_gil(lambda: vkskin.evaluate_cpu(model, time=times, clip="Run"))
    assert call_releases_the_gil(lambda: gpu.evaluate(model, time=times, clip="Run"))
    # Two threads on one Gpu: the calls are serialized, and each gets its own answer.
    results = {}

    def run(name, clip):
        results[name] = gpu.evaluate(model, time=times[:50], clip=clip)

    threads = [threading.Thread(target=run, args=(c, c)) for c in ("Walk", "Run")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for clip in ("Walk", "Run"):
        alone = gpu.evaluate(model, time=times[:50], clip=clip)
        assert np.array_equal(results[clip].positions[0], alone.positions[0])
