"""Synchronization validation: renders are clean, and a missing barrier is reported.

``POLYSHADE_VALIDATION=sync`` makes Context chain VkValidationFeaturesEXT
with VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT into the
instance. Each check runs in a subprocess, so that the layer setting cannot
leak into the session's Renderer.

What the layer cannot see: the barrier after the count pass. The large-
triangle raster records ``count_large`` (glsl/passes/raster_large.comp with
COUNT_PASS) before ``raster_large`` with a barrier between (host/render/
compute.py ``_record``); the count pass adds to ``block_counts`` with
``atomicAdd`` and nothing else, raster_large only loads from it. The layer
(vulkan-validationlayers 1.3.239, Debian 12) classes a storage-buffer
binding of a dispatch as written only where the shader stores to it: an
atomic read-modify-write is taken for a read (SYNC_COMPUTE_SHADER_SHADER_
STORAGE_READ). So with that barrier removed the two dispatches are a read
after a read, which is no hazard, and nothing is reported. Shown with
three one-line shaders on one buffer, two dispatches and no barrier
(``ATOMIC_PROBE``): atomicAdd then a load is not reported; a store then a
load is (SYNC-HAZARD-READ-AFTER-WRITE, prior usage STORAGE_WRITE); atomicAdd
then a store is reported as a write after a *read* (prior usage
STORAGE_READ): the atomic was tracked as a read. (The same layer also
reports no write after write between two dispatches that both store to a
buffer; fills, as in ``MISSING_BARRIER``, it does see.) Every buffer that a
pass writes with atomics only is the same blind spot.

So the count pass's barrier is checked in the recording instead:
``CommandLog`` wraps polyshade.gpu.commands.Recording's methods and logs
each command buffer's fills, dispatches (by pass name) and barriers, and
``count_raster_gaps`` finds every raster_large dispatch with a count_large
dispatch since the last barrier, and every count_large after a raster_large
(a chunk counted after another chunk's raster). With
``CommandLog(skip_after="count_large")`` the barrier after the count pass is
left out of the recording: the layer stays silent and the check finds it.

The layer of Debian 13 (vulkan-validationlayers 1.4.309) behaves the same
once its setting ``syncval_shader_accesses_heuristic`` is on, which Context
turns on where the layer has it (without it that layer reported none of the
three probes); it gives a message's id apart from its text (Context puts it
back in front: "[ SYNC-HAZARD-... ] ...") and words the prior usage as an
access at a stage, which ``prior_usage`` below reads back into the older
name.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

from polyshade.gpu import commands
from polyshade.scene.format import Camera, Image, Light, Object, Scene

HERE = os.path.dirname(os.path.abspath(__file__))


class CommandLog:
    """Logs what each Recording records: ("fill", buffer name), ("dispatch", pass name), ("barrier",).

    ``install(setattr)`` wraps the methods of polyshade.gpu.commands.Recording
    (pytest's ``monkeypatch.setattr`` undoes it after the test). With
    ``skip_after`` the first barrier after a dispatch of that pass is left out
    of the command buffer (and logged as ("skipped",)).
    """

    def __init__(self, skip_after: str | None = None):
        self.skip_after = skip_after
        self.logs: dict = {}  # id(Recording) -> (Recording, its log since its last begin)

    def log(self, rec) -> list:
        return self.logs[id(rec)][1]

    def install(self, setattr=setattr):
        R, logs, skip_after = commands.Recording, self.logs, self.skip_after
        begin, barrier, fill = R.begin, R.barrier, R.fill
        dispatch, dispatch_indirect = R.dispatch, R.dispatch_indirect

        def log_begin(rec):
            logs[id(rec)] = (rec, [])
            rec._skip_next_barrier = False
            begin(rec)

        def log_barrier(rec):
            if rec._skip_next_barrier:
                rec._skip_next_barrier = False
                logs[id(rec)][1].append(("skipped",))
                return
            logs[id(rec)][1].append(("barrier",))
            barrier(rec)

        def log_fill(rec, buffer, *a, **k):
            logs[id(rec)][1].append(("fill", buffer.name))
            fill(rec, buffer, *a, **k)

        def logged(method):
            def log_dispatch(rec, cpass, *a, **k):
                logs[id(rec)][1].append(("dispatch", cpass.name))
                if cpass.name == skip_after:
                    rec._skip_next_barrier = True
                method(rec, cpass, *a, **k)

            return log_dispatch

        setattr(R, "begin", log_begin)
        setattr(R, "barrier", log_barrier)
        setattr(R, "fill", log_fill)
        setattr(R, "dispatch", logged(dispatch))
        setattr(R, "dispatch_indirect", logged(dispatch_indirect))
        return self


def count_raster_gaps(log: list) -> list:
    """Indices in ``log`` of a raster_large dispatch with a count_large dispatch since the last barrier,
    and of a count_large dispatch after a raster_large one."""
    gaps, counted, rastered = [], False, False
    for i, cmd in enumerate(log):
        if cmd == ("barrier",):
            counted = False
        elif cmd == ("dispatch", "count_large"):
            counted = True
            if rastered:
                gaps.append(i)
        elif cmd == ("dispatch", "raster_large"):
            rastered = True
            if counted:
                gaps.append(i)
    return gaps


def large_triangles(size: int = 64) -> Scene:
    """Two triangles across most of the image: pieces of many 8x8 blocks, so the count pass is recorded."""
    return Scene(image=Image(width=size, height=size), camera=Camera(eye=(0.0, 0.0, 2.0)),
                 lights=[Light(type="point", position=(0.3, 0.2, 0.4))],
                 objects=[Object(primitive="plane", params={"size": 1.6})])

RENDERS = textwrap.dedent("""
    from polyshade.render.renderer import Renderer
    from polyshade.science import extremes as X
    r = Renderer()
    assert r.ctx.validation
    for name in ("near_plane_crossing", "subpixel", "huge_1e5"):
        for mode in ("flat", "gouraud", "phong"):
            for precision in ("fp16", "fp32", "fp64"):
                r.render(X.case(name).make(24), mode=mode, precision=precision)
    # a banded image: several recordings, one after the other
    for _y0, _band in r.render_bands(X.case("subpixel").make(24), max_band_rows=8, mode="phong"):
        pass
    r.close()
    print("clean")
""")

MISSING_BARRIER = textwrap.dedent("""
    from polyshade.gpu.commands import Recording
    from polyshade.gpu.memory import Buffer
    from polyshade.render.renderer import Renderer
    r = Renderer()
    buf = Buffer(r.ctx, 4096, name="scratch")
    rec = Recording(r.ctx, r.pool)
    rec.begin()
    rec.fill(buf, 1)
    rec.fill(buf, 2)  # write after write, no barrier between
    rec.end()
    rec.submit()
    print("MESSAGES", len(r.ctx.messages))
    print("\\n".join(r.ctx.messages))
    rec.destroy(); buf.destroy(); r.close()
""")


# three one-line shaders on one buffer, two dispatches with no barrier between: what the layer reports
ATOMIC_PROBE = textwrap.dedent("""
    import pathlib, re, sys, tempfile
    from polyshade.gpu.commands import Recording
    from polyshade.gpu.memory import Buffer
    from polyshade.gpu.pipeline import ComputePass
    from polyshade.render.renderer import Renderer
    SOURCE = ("#version 460\\nlayout(local_size_x = 64) in;\\n"
              "layout(std430, binding = 0) buffer Data { uint x[]; };\\n"
              "layout(std430, binding = 1) buffer Out { uint y[]; };\\n"
              "void main() { uint i = gl_GlobalInvocationID.x; %s }\\n")
    BODY = {"atomic": "atomicAdd(x[i], 1u);", "store": "x[i] = 7u;", "load": "y[i] = x[i];"}
    def prior_usage(m):
        # the layer of SDK 1.3 names it ("prior_usage: SYNC_..."); that of SDK 1.4 gives the
        # access and the stage ("... at VK_PIPELINE_STAGE_2_Y_BIT does not conflict with a prior
        # write (VK_ACCESS_2_X_BIT) at the same stage"), the same name's two parts: SYNC_Y_X
        u = re.search(r"prior_usage: (\\w+)", m)
        if u:
            return u.group(1)
        a = re.search(r"at VK_PIPELINE_STAGE_2_(\\w+)_BIT does not conflict with a prior (?:write|read) "
                      r"\\(VK_ACCESS_2_(\\w+)_BIT\\) at (?:the same stage|VK_PIPELINE_STAGE_2_(\\w+)_BIT)", m)
        return f"SYNC_{a.group(3) or a.group(1)}_{a.group(2)}"
    r = Renderer()
    folder = pathlib.Path(tempfile.mkdtemp())
    x, y = Buffer(r.ctx, 4096, name="x"), Buffer(r.ctx, 4096, name="y")
    passes = {}
    for name, body in BODY.items():
        (folder / f"{name}.comp").write_text(SOURCE % body)
        passes[name] = ComputePass(r.ctx, str(folder / f"{name}.comp"), bindings={0: "storage", 1: "storage"},
                                   name=name)
        passes[name].bind({0: x, 1: y})
    for first, then in (("atomic", "load"), ("store", "load"), ("atomic", "store")):
        rec = Recording(r.ctx, r.pool)
        rec.begin()
        rec.fill(x, 0)
        rec.fill(y, 0)
        rec.barrier()
        rec.dispatch(passes[first], (16, 1, 1))
        rec.dispatch(passes[then], (16, 1, 1))
        rec.end()
        rec.submit()
        found = [(re.search(r"\\[ (SYNC-[A-Z-]+) \\]", m).group(1), prior_usage(m)) for m in r.ctx.messages]
        print("PROBE", first, then, *[f"{h}/{u}" for h, u in found])
        r.ctx.messages.clear()
        rec.destroy()
    x.destroy(); y.destroy(); r.close()
""")

# the barrier after the count pass left out: the layer's messages, and the recording check's findings
COUNT_BARRIER_REMOVED = textwrap.dedent(f"""
    import sys
    sys.path.insert(0, {HERE!r})
    from test_sync_validation import CommandLog, count_raster_gaps, large_triangles
    from polyshade.render.renderer import Renderer
    log = CommandLog(skip_after="count_large").install()
    from polyshade.errors import ValidationError
    r = Renderer()
    scene = large_triangles()
    try:
        r.render(scene)
        messages = r.ctx.messages
    except ValidationError as e:
        messages = e.messages
    backend = r.upload(scene)
    print("COUNT_RECORDED", backend.count_recorded)
    for rec in backend.recordings:
        print("LOG", *[" ".join(cmd) for cmd in log.log(rec)], sep=" | ")
        print("GAPS", len(count_raster_gaps(log.log(rec))))
    print("MESSAGES", len(messages))
    print("\\n".join(messages))
    r.close()
""")


def _run(code):
    env = dict(os.environ, POLYSHADE_VALIDATION="sync")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


def test_renders_are_clean_under_sync_validation():
    proc = _run(RENDERS)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "clean" in proc.stdout


def test_a_missing_barrier_is_reported():
    proc = _run(MISSING_BARRIER)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "SYNC-HAZARD-WRITE-AFTER-WRITE" in proc.stdout, proc.stdout[-3000:]


def test_reference_comparisons_are_clean_under_sync_validation(tmp_path):
    """The suite's own image comparisons (every mode and interpolation on 13
    scenes, with clipping, culling, mirrors, several objects) run again, in a
    pytest of their own, with synchronization validation on: a hazard fails
    a render there, so the inner run would fail."""
    env = dict(os.environ, POLYSHADE_VALIDATION="sync")
    here = os.path.dirname(os.path.abspath(__file__))
    # the inner run finds pyproject.toml above the files, so it too spreads them over workers
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           os.path.join(here, "test_render_vs_reference.py"), os.path.join(here, "test_raster_rules.py")],
                          capture_output=True, text=True, env=env, timeout=900, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert " passed" in proc.stdout and "failed" not in proc.stdout.splitlines()[-1]


def test_the_layer_takes_an_atomic_for_a_read():
    """Why the missing barrier after the count pass is not reported (see the module docstring)."""
    proc = _run(ATOMIC_PROBE)
    assert proc.returncode == 0, proc.stderr[-3000:]
    found = {tuple(line.split()[1:3]): line.split()[3:] for line in proc.stdout.splitlines() if line.startswith("PROBE")}
    assert len(found) == 3, proc.stdout[-3000:]
    # the probe sees a missing barrier where the first dispatch stores
    assert found[("store", "load")] == ["SYNC-HAZARD-READ-AFTER-WRITE/SYNC_COMPUTE_SHADER_SHADER_STORAGE_WRITE"]
    # an atomic first is a read to the layer: a read after it is no hazard, a write after it is one after a read.
    # Should this fail because the layer now reports the first pair, the layer sees atomics as writes:
    # then a render with the count pass's barrier removed can be asserted reported by it.
    assert found[("atomic", "load")] == [], found
    assert found[("atomic", "store")] == ["SYNC-HAZARD-WRITE-AFTER-READ/SYNC_COMPUTE_SHADER_SHADER_STORAGE_READ"]


def test_the_count_pass_barrier_removed_is_found_in_the_recording():
    proc = _run(COUNT_BARRIER_REMOVED)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout
    assert "COUNT_RECORDED True" in out, out[-3000:]
    logs = [line for line in out.splitlines() if line.startswith("LOG")]
    assert len(logs) == 1 and "dispatch count_large | skipped | dispatch raster_large" in logs[0], out[-3000:]
    assert "GAPS 1" in out, out[-3000:]
    # the layer does not see it (atomics are reads to it: test_the_layer_takes_an_atomic_for_a_read)
    assert "MESSAGES 0" in out, out[-3000:]


def test_a_barrier_follows_the_count_pass(renderer, monkeypatch):
    """In each band's recording a barrier lies between the count pass and raster_large, and every chunk is
    counted before any chunk's raster: one band and chunk, and three bands of two chunks."""
    log = CommandLog().install(monkeypatch.setattr)
    for kw in ({}, {"max_chunk_faces": 1, "max_band_rows": 24}):
        scene = large_triangles(size=64 + len(kw))  # a scene of its own: a backend made in this test
        renderer.render(scene, **kw)
        backend = renderer.upload(scene, **kw)
        assert backend.count_recorded and backend.chunks == (2 if kw else 1), kw
        assert len(backend.recordings) == (3 if kw else 1), kw
        for rec in backend.recordings:
            cmds = log.log(rec)
            assert cmds.count(("dispatch", "count_large")) == backend.chunks, cmds
            assert cmds.count(("dispatch", "raster_large")) == backend.chunks, cmds
            assert count_raster_gaps(cmds) == [], cmds
    # the check finds the barrier missing
    assert count_raster_gaps([("dispatch", "count_large"), ("dispatch", "raster_large")]) == [1]
    assert count_raster_gaps([("dispatch", "count_large"), ("barrier",), ("dispatch", "raster_large"),
                              ("dispatch", "count_large")]) == [3]
