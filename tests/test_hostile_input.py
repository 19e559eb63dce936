"""Hostile input: each failure found by the reliability run, refused with one line and exit 2.

Deeply nested TOML (was RecursionError), /dev/zero as the scene (ran 22 s
into MemoryError), primitives within their documented counts that need more
memory than there is (MemoryError, "Unable to allocate 64 GiB"), values up
to 1e308 that overflowed float32 (+inf in --raw), extreme values within the
limits that printed numpy RuntimeWarnings, OBJ index 0, a mesh path that is
a folder. Each input goes through ``polyshade.cli.main.main`` in this
process (tests/fuzz_inputs.run_case: every Python warning recorded, stderr
captured) unless a separate process is the point.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from fuzz_inputs import run_case

import polyshade.scene.limits as limits

SMALL = '[image]\nwidth = 24\nheight = 24\n'
BOX = SMALL + '[[object]]\nprimitive = "box"\n'


@pytest.fixture
def folder(tmp_path):
    d = tmp_path / "case"
    d.mkdir()
    return d


def refused(folder, scene, *needles, mesh=None, extra=()):
    outcome, line = run_case(folder, scene, mesh, extra)
    assert outcome.startswith("exit 2: "), (outcome, line)
    for n in needles:
        assert n in line, (n, line)
    return line


@pytest.mark.parametrize("kind", ["array", "table"])
def test_deep_nesting(folder, kind):
    value = "[" * 5000 + "]" * 5000 if kind == "array" else "{a = " * 3000 + "1" + "}" * 3000
    refused(folder, f"x = {value}\n", "nested more than 32 deep", "line 1")


def test_nesting_within_the_limit_is_read(folder):
    # 30 levels inside one key: parsed, then refused for the unknown key (not for the nesting)
    line = refused(folder, BOX + "[render]\nx = " + "[" * 30 + "]" * 30 + "\n", "render.x: unknown key")
    assert "nested" not in line


def test_brackets_in_strings_and_comments_do_not_count(folder):
    outcome, detail = run_case(folder, BOX + '[[light]]\ntype = "point"\n# [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n'
                               '[object.material]\n' + "\n", None)
    assert outcome == "image", detail
    outcome, detail = run_case(folder, BOX + 'name = "' + "[" * 100 + '\\"' + "{" * 100 + '"\n')
    assert outcome == "image", detail


def test_dev_zero_as_the_scene_is_refused_at_once():
    t = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", "/dev/zero", "-o", "/tmp/never.png"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.strip() == "polyshade: /dev/zero: not a regular file (a device or pipe)"
    assert time.monotonic() - t < 20  # the interpreter's start; it was 22 s of reading before MemoryError


def test_scene_file_too_large(folder):
    refused(folder, BOX + "# " + "x" * (1 << 20) + "\n", "more than the limit of 1 MiB")


@pytest.mark.parametrize("prim", ['primitive = "uv_sphere"\nrings = 4096\nsegments = 4096',
                                  'primitive = "torus"\nmajor_sections = 65536\nminor_sections = 65536',
                                  'primitive = "torus"\nmajor_sections = 65536\nminor_sections = 4096'])
def test_big_primitives_are_refused_before_allocation(folder, prim):
    t = time.monotonic()
    line = refused(folder, SMALL + f"[[object]]\n{prim}\n", "triangles")
    assert "of memory" in line or "more than the limit of 100,000,000" in line
    assert time.monotonic() - t < 5  # nothing was made


def test_memory_estimate_against_max_memory(folder):
    # 2 x 150 x 150 = 45,000 triangles at 450 bytes each, 20.25 MB, plus 200 MiB for the process and
    # 576 pixels at 200 bytes: 229.8 MB = 219.2 MiB, over 210 MiB
    scene = SMALL + '[[object]]\nprimitive = "torus"\nmajor_sections = 150\nminor_sections = 150\n'
    line = refused(folder, scene, "needs about 219 MiB", "45,000 triangles", "--max-memory",
                   extra=("--max-memory", "210M"))
    assert "more than the 210 MiB" in line
    outcome, detail = run_case(folder, scene, extra=("--max-memory", "1G"))
    assert outcome == "image", detail


def test_memory_limit_reads_mem_available(monkeypatch):
    monkeypatch.setattr(limits, "_mem_available", lambda: 300 << 20)
    monkeypatch.setattr(limits, "_max_memory", None)
    monkeypatch.delenv("POLYSHADE_MAX_MEMORY", raising=False)
    with pytest.raises(limits.InputError, match="available memory"):
        limits.check_memory("s", 1_000_000, 0, 100)
    # 100 pixels hold the shade payload of at most 100 // 32 = 3 triangles, 192 bytes each
    assert limits.check_memory("s", 1000, 0, 100) == limits.BASE_BYTES + 1000 * 450 + 3 * 192 + 100 * 200


def test_banded_images_count_a_band_at_full_cost(monkeypatch):
    # a 16384 x 16384 image is drawn in bands of at most 8,388,608 pixels; the rest only held:
    # 200 MiB + 44 bytes x 12 + 200 x 8,388,608 + 32 x (268,435,456 - 8,388,608)
    # = 209,715,200 + 528 + 1,677,721,600 + 8,321,499,136 = 10,208,936,464 bytes (9.5 GiB)
    monkeypatch.setattr(limits, "_mem_available", lambda: 16 << 30)
    monkeypatch.setattr(limits, "_max_memory", None)
    monkeypatch.delenv("POLYSHADE_MAX_MEMORY", raising=False)
    assert limits.check_memory("s", 0, 44, 16384 * 16384) == 10_208_936_464


def test_max_memory_ends_with_its_command(folder):
    # --max-memory bounds the command it was given to, not later work in the same process
    run_case(folder, SMALL + '[[object]]\nprimitive = "box"\n', extra=("--max-memory", "1G"))
    assert limits._max_memory is None


@pytest.mark.parametrize("key,value", [("[[light]]\ntype = \"point\"\nintensity", "[1e308, 1, 1]"),
                                       ("[image]\nbackground", "[1e308, 0, 0]"),
                                       ("[[object]]\nprimitive = \"box\"\nscale", "1e300"),
                                       ("[camera]\neye", "[0, 0, 1e300]"),
                                       ("[[object]]\nprimitive = \"box\"\n[object.material]\nks", "1e308"),
                                       ("[[object]]\nprimitive = \"box\"\n[object.material]\nshininess", "1e308"),
                                       ("[[object]]\nprimitive = \"box\"\ntranslate", "[1e-300, 0, 0]")])
def test_values_past_float32_are_refused(folder, key, value):
    scene = '[[object]]\nprimitive = "icosphere"\n' + f"{key} = {value}\n"
    refused(folder, scene, "in magnitude", "got 1e")


def test_values_at_the_limits_give_finite_raw_colours(folder):
    scene = ('[image]\nwidth = 24\nheight = 24\n[[light]]\ntype = "point"\nposition = [1e18, 1e18, 1e18]\n'
             'intensity = [1e6, 1e6, 1e6]\nattenuation = [1e-18, 0, 0]\n'
             '[[object]]\nprimitive = "icosphere"\n[object.material]\nks = 1e6\nkd = 1e6\nka = 1e6\n'
             'color = [1e6, 0, 1e-18]\nspecular_color = [1e6, 1e6, 1e6]\nshininess = 1e18\n')
    outcome, detail = run_case(folder, scene)
    assert outcome == "image", detail
    raw = np.load(folder / "o.npy")
    assert np.isfinite(raw).all() and raw.max() <= 1.0 and raw.max() > 0.5  # clamped, lit


# inputs that used to print numpy RuntimeWarnings (or raise) while being accepted
WARNED = [
    '[[object]]\nprimitive = "cylinder"\nradius = 1e17',
    '[[object]]\nprimitive = "cylinder"\nheight = 1e17',
    '[[object]]\nprimitive = "uv_sphere"\nradius = 1e17',
    '[[object]]\nprimitive = "torus"\nmajor = 1e17',
    '[[object]]\nprimitive = "torus"\nminor = 1e17',
    '[[object]]\nprimitive = "icosphere"\nradius = 1e-18',
    '[camera]\nfov_y = 1e-18\n[[object]]\nprimitive = "icosphere"',
    '[[object]]\nprimitive = "box"\ntranslate = [1e300, 0, 0]',
    '[[object]]\nprimitive = "box"\nscale = 1e300',
    '[camera]\neye = [0, 0, 1e300]\n[[object]]\nprimitive = "box"',
    '[[object]]\nprimitive = "box"\n[object.material]\nshininess = 1e308',
    '[[object]]\nprimitive = "box"\n[object.material]\nks = 1e308',
    '[[light]]\ntype = "point"\nintensity = [1e308, 1, 1]\n[[object]]\nprimitive = "box"',
    '[[object]]\nprimitive = "box"\nscale = 1e18\ntranslate = [1e18, 0, 0]',
]


@pytest.mark.parametrize("scene", WARNED)
def test_no_python_warning_reaches_the_user(folder, scene):
    outcome, detail = run_case(folder, SMALL + scene + "\n", max_memory=None)
    assert outcome == "image" or outcome.startswith("exit 2: "), (outcome, detail)


def test_obj_index_zero_names_file_and_line(folder):
    obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n# a comment\nf 0 1 2\n"
    line = refused(folder, SMALL + '[[object]]\nmesh = "m.obj"\n', "m.obj", "line 5", "index 0", mesh=("obj", obj))
    assert "OBJ indices start at 1" in line
    refused(folder, SMALL + '[[object]]\nmesh = "m.obj"\n', "line 4", "index 0",
            mesh=("obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/0 0/3\n"))


def test_mesh_vertex_past_float32(folder):
    obj = b"v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n"
    refused(folder, SMALL + '[[object]]\nmesh = "m.obj"\n', "vertex 1", "float32", mesh=("obj", obj))


@pytest.mark.parametrize("fmt", ["binary_little_endian", "ascii"])
def test_ply_counts_past_the_file_are_refused_before_allocation(folder, fmt):
    # found by bench/fuzz.py: in a binary PLY, a face count of 2e21 raised numpy's "Maximum allowed
    # dimension exceeded", 1.2e11 "Unable to allocate 926 GiB", before the data was looked at (the
    # ASCII reader counted its lines first already)
    for count in ("1999999999999999999992", "124294967296"):
        ply = (f"ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
               f"element face {count}\nproperty list uchar int vertex_indices\nend_header\n").encode()
        ply += b"\0" * 48 if fmt != "ascii" else b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
        refused(folder, SMALL + '[[object]]\nmesh = "m.ply"\n', "declares", "rows", mesh=("ply", ply))


def test_mesh_path_that_is_a_folder(folder):
    (folder / "d.obj").mkdir()
    refused(folder, SMALL + '[[object]]\nmesh = "d.obj"\n', "object[0].mesh: is a directory")


def test_mesh_file_size_and_face_limits(folder, monkeypatch):
    monkeypatch.setattr(limits, "MAX_MESH_BYTES", 100)
    refused(folder, SMALL + '[[object]]\nmesh = "m.obj"\n', "more than the limit of")
    monkeypatch.setattr(limits, "MAX_MESH_BYTES", 1 << 30)
    monkeypatch.setattr(limits, "MAX_FACES", 5)
    refused(folder, SMALL + '[[object]]\nmesh = "m.obj"\n', "12 triangles, more than the limit of 5")


def test_toml_depth_scanner():
    assert limits.toml_depth("a = [[1]]\n", 2) == (0, 0)
    assert limits.toml_depth("a = 1\nb = [[[1]]]\n", 2) == (3, 2)
    assert limits.toml_depth('a = "[[[[\\"[[["\n', 2) == (0, 0)
    assert limits.toml_depth("a = '''[[[\n[[['''\n", 2) == (0, 0)
    assert limits.toml_depth('a = """[[[\n"[[["""\nb = [[[1]]]', 2) == (3, 3)
