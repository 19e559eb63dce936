"""One Renderer shared by threads: every image equals the single-thread render, no validation message.

The Renderer holds one lock over every use of its device (upload, submit,
readback, freeing scenes, close), so threads take turns. These tests run
under the Khronos validation layer, whose thread-safety checks are on by
default; ``test_thread_safety_validation_is_on`` shows that they are, by
breaking the rule on purpose (two threads submitting past the lock) in a
subprocess and finding the layer's Threading message.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

from polyshade.errors import DeviceError
from polyshade.render.renderer import Renderer
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene

MODES = ("flat", "gouraud", "phong")


def scene(primitive, params=None, width=48, height=40):
    return Scene(
        image=Image(width=width, height=height),
        camera=Camera(eye=(0.0, 1.0, 3.5)),
        lights=[Light(type="point", position=(2.0, 2.0, 3.0)),
                Light(type="directional", direction=(-1.0, -0.5, -1.0), intensity=(0.4, 0.4, 0.4))],
        objects=[Object(primitive=primitive, params=params or {}, rotate=(25.0, 35.0, 0.0),
                        material=Material(ks=0.5, shininess=24.0))],
    )


SCENES = [scene("torus", {"minor": 0.35}), scene("icosphere", {"subdivisions": 2}), scene("box"),
          scene("cylinder", {"sections": 20})]


def key(frame):
    return frame.image.tobytes(), frame.color.tobytes(), frame.visibility.tobytes()


def alone(renderer, jobs):
    """Each (scene, options) rendered from this thread only: the expected result."""
    return {i: key(renderer.render(s, **o)) for i, (s, o) in enumerate(jobs)}


def in_threads(renderer, jobs, threads, rounds=3):
    """Every job rendered ``rounds`` times by each of ``threads`` threads, all at once; results and errors."""
    results, errors = [], []
    start = threading.Barrier(threads)

    def work(t):
        start.wait()
        for k in range(rounds):
            for j in range(len(jobs)):
                i = (j + t + k) % len(jobs)  # threads start on different jobs, then meet on the same ones
                try:
                    results.append((i, key(renderer.render(jobs[i][0], **jobs[i][1]))))
                except Exception as exc:
                    errors.append(f"{type(exc).__name__}: {exc}")

    pool = [threading.Thread(target=work, args=(t,)) for t in range(threads)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    return results, errors


@pytest.mark.parametrize("threads", [2, 4])
def test_threads_on_the_same_scene(renderer, threads):
    jobs = [(SCENES[0], {"mode": "phong"})]
    expected = alone(renderer, jobs)
    results, errors = in_threads(renderer, jobs, threads, rounds=4)
    assert errors == []
    assert len(results) == 4 * threads
    assert all(r == expected[i] for i, r in results)


@pytest.mark.parametrize("threads", [2, 4])
def test_threads_on_different_scenes_modes_and_backends(renderer, threads):
    jobs = [(s, {"mode": MODES[i % 3], "backend": "graphics" if i == 3 else "compute"})
            for i, s in enumerate(SCENES)]
    expected = alone(renderer, jobs)
    assert len(set(expected.values())) == len(jobs)  # four different images
    results, errors = in_threads(renderer, jobs, threads, rounds=2)
    assert errors == []
    assert len(results) == 2 * threads * len(jobs)
    assert all(r == expected[i] for i, r in results)


def test_threads_with_more_scenes_than_kept():
    # keep_scenes=1: another thread's render evicts the scene whose bands are being yielded; the band
    # generator's scene is pinned until it finishes, so its later bands still come from live buffers
    with Renderer(validation=True, keep_scenes=1) as r:
        big = scene("torus", {"minor": 0.35}, width=64, height=64)
        whole = r.render(big, max_band_rows=16)
        jobs = [(s, {}) for s in SCENES[1:3]]
        expected = alone(r, jobs)
        errors, bands = [], []
        first_band, evicted = threading.Event(), threading.Event()

        def banded():
            try:
                for y0, band in r.render_bands(big, max_band_rows=16):
                    bands.append((y0, band.color.copy()))
                    if y0 == 0:
                        first_band.set()
                        assert evicted.wait(120)
            except Exception as exc:
                errors.append(repr(exc))

        def others():
            try:
                assert first_band.wait(120)
                for i, (s, o) in enumerate(jobs):  # each upload evicts what was kept
                    assert key(r.render(s, **o)) == expected[i]
                evicted.set()
            except Exception as exc:
                errors.append(repr(exc))
                evicted.set()

        pool = [threading.Thread(target=banded), threading.Thread(target=others)]
        for t in pool:
            t.start()
        for t in pool:
            t.join()
        assert errors == []
        assert [y0 for y0, _ in bands] == [0, 16, 32, 48]
        assert np.array_equal(np.concatenate([c for _, c in bands]), whole.color)
        assert r._retired == [] and r._pins == {}  # the pinned scene was freed when its bands ended


def test_a_renderer_per_thread_in_parallel(renderer):
    # the other way to use threads: each its own Renderer (own device and queue), no lock shared
    jobs = [(SCENES[0], {"mode": "phong"}), (SCENES[1], {"mode": "gouraud"})]
    expected = alone(renderer, jobs)
    got, errors = {}, []

    def work(i):
        try:
            with Renderer(validation=True) as own:
                got[i] = [key(own.render(jobs[i][0], **jobs[i][1])) for _ in range(2)]
        except Exception as exc:
            errors.append(repr(exc))

    pool = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in pool:
        t.start()
    for t in pool:
        t.join()
    assert errors == []
    assert got == {i: [expected[i]] * 2 for i in range(2)}


def test_close_waits_for_the_render_in_progress_and_later_renders_are_refused():
    r = Renderer(validation=True)
    s = SCENES[0]
    expected = key(r.render(s))
    done, refused, wrong = [], [], []
    started = threading.Event()

    def work():
        for _ in range(200):
            try:
                k = key(r.render(s))
                started.set()
                (done if k == expected else wrong).append(1)
            except DeviceError as exc:
                refused.append(str(exc))
                return

    t = threading.Thread(target=work)
    t.start()
    assert started.wait(60)
    r.close()  # while the other thread renders
    t.join(60)
    assert not t.is_alive()
    assert wrong == [] and done
    assert len(refused) == 1 and "closed" in refused[0]
    with pytest.raises(DeviceError, match="closed"):
        r.render(s)
    r.close()  # again: nothing happens


CANARY = """
import threading
from polyshade.render.renderer import Renderer
from polyshade.scene.format import Object, Scene
r = Renderer(validation=True)
b = r.upload(Scene(objects=[Object(primitive="torus")]), width=64, height=64)
b.run_band(0)
r.ctx.messages.clear()
stop = threading.Event()
def submit():
    for _ in range(200):
        b.run_band(0)
    stop.set()
def wait():  # past the Renderer's lock, on purpose: a second thread uses the queue meanwhile
    while not stop.is_set():
        r.ctx.vk.vkQueueWaitIdle(r.ctx.queue)
pool = [threading.Thread(target=submit), threading.Thread(target=wait)]
[t.start() for t in pool]
[t.join() for t in pool]
print(sum("Threading" in m for m in r.ctx.messages))
r.ctx.messages.clear()
r.close()
"""


def test_thread_safety_validation_is_on(tmp_path):
    # nothing in the environment or a layer settings file turns the layer's thread-safety checks off ...
    assert "THREAD_SAFETY" not in os.environ.get("VK_LAYER_DISABLES", "").upper()
    for folder in (os.getcwd(), os.environ.get("VK_LAYER_SETTINGS_PATH", "")):
        settings = os.path.join(folder, "vk_layer_settings.txt") if folder and os.path.isdir(folder) else folder
        if settings and os.path.isfile(settings):
            assert "thread_safety" not in open(settings).read().lower()
    # ... and breaking the rule is reported: the lock is what keeps the other tests silent
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(CANARY)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert int(r.stdout.split()[-1]) > 0, r.stdout
