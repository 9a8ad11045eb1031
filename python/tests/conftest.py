# SPDX-License-Identifier: MIT
# Shared pieces of the vkskin module's tests: where the sources, models and the vkskin tool are,
# one validated GPU for the session (any validation message fails the test that caused it), and
# the tool's JSON and pictures to compare with.
import functools
import json
import os
import pathlib
import struct
import subprocess
import zlib

import numpy as np
import pytest

import vkskin

SOURCE_DIR = pathlib.Path(os.environ.get("VKSKIN_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
MODELS = SOURCE_DIR / "data" / "models"
SCENES = SOURCE_DIR / "data" / "scenes"
EXE = os.environ.get("VKSKIN_EXE", "")


def run_tool(*args):
    """Runs the vkskin tool; returns its stdout (bytes). Skips the test where the tool is not built."""
    if not EXE:
        pytest.skip("the vkskin tool is not built (VKSKIN_EXE unset)")
    run = subprocess.run([EXE, *map(str, args)], capture_output=True, timeout=120)
    if run.returncode != 0:
        raise AssertionError(f"vkskin {' '.join(map(str, args))}: exit {run.returncode}: {run.stderr.decode()}")
    return run.stdout


def tool_error(*args):
    """The tool's one-line error text (after 'error: ') for a command that must fail."""
    if not EXE:
        pytest.skip("the vkskin tool is not built (VKSKIN_EXE unset)")
    run = subprocess.run([EXE, *map(str, args)], capture_output=True, timeout=120)
    assert run.returncode not in (0,) and run.returncode < 128, run.returncode
    line = run.stderr.decode().strip().splitlines()[-1]
    assert line.startswith("error: "), line
    return line[len("error: "):]


@functools.lru_cache(maxsize=None)
def _tool_json(args):
    return json.loads(run_tool(*args))


def tool_json(*args):
    """The tool's JSON output; each distinct command runs once per session."""
    return _tool_json(tuple(map(str, args)))


def matrix(world16):
    """SPEC 4's 16 column-major numbers as numpy's row-major 4 x 4."""
    return np.array(world16, dtype=np.float64).reshape(4, 4).T


@pytest.fixture(scope="session")
def session_gpu():
    return vkskin.Gpu(validation="required")


@pytest.fixture
def gpu(session_gpu):
    """The session's GPU, with the Khronos validation layer; a test fails on any new message."""
    assert session_gpu.validation_enabled
    before = session_gpu.validation_messages
    yield session_gpu
    assert session_gpu.validation_messages == before, session_gpu.last_validation_message


def decode_png(data):
    """8-bit RGBA, non-interlaced PNG (what vkskin writes) -> H x W x 4 uint8, without numpy loops
    over pixels except for the filters that depend on the pixel to the left."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert (depth, color, interlace) == (8, 6, 0)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, 1 + 4 * width)
    out = np.zeros((height, 4 * width), dtype=np.int32)
    prev = np.zeros(4 * width, dtype=np.int32)
    for y in range(height):
        kind, row = raw[y, 0], raw[y, 1:].astype(np.int32)
        if kind == 0:
            cur = row
        elif kind == 2:
            cur = (row + prev) & 255
        else:
            cur = np.zeros_like(row)
            for x in range(4 * width):
                a = cur[x - 4] if x >= 4 else 0
                b = prev[x]
                c = prev[x - 4] if x >= 4 else 0
                if kind == 1:
                    pred = a
                elif kind == 3:
                    pred = (a + b) // 2
                else:  # Paeth
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (row[x] + pred) & 255
        out[y] = cur
        prev = cur
    return out.reshape(height, width, 4).astype(np.uint8)
