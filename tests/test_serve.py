"""``polyshade serve``: the page in a real browser (Debian's chromium, headless), its HTTP API and websocket.

The server runs as the command line starts it (a subprocess, the Khronos
validation layer on). The pictures it sends are held bit for bit against
``Renderer.render`` of scenes built here by hand (the lecture scene, the
light placed by the rule of docs/serve.md, written out below), and the
numbers the page shows against ``polyshade.science.metrics`` of those
frames and of the ray-cast truth.
"""

from __future__ import annotations

import asyncio
import dataclasses
import io
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

from polyshade.science import metrics, truth
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


# ---------------------------------------------------------------------------
# the server, as the command line starts it
# ---------------------------------------------------------------------------


def start_server(args, env_extra=None, wait_for="http://"):
    env = dict(os.environ, POLYSHADE_VALIDATION="1", PYTHONUNBUFFERED="1", **(env_extra or {}))
    proc = subprocess.Popen([sys.executable, "-m", "polyshade", "serve", "--port", "0", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if wait_for not in line:
        proc.kill()
        raise AssertionError(f"serve printed {line!r}, stderr {proc.stderr.read()!r}")
    url = line.split()[2]
    return proc, url


@pytest.fixture(scope="module")
def folder():
    d = Path(tempfile.mkdtemp(prefix="polyshade-serve-"))
    scenes = d / "scenes"
    scenes.mkdir()
    shutil.copy(ROOT / "tests" / "meshes" / "spot.obj", scenes / "spot.obj")
    (scenes / "spot.toml").write_text('[image]\nwidth = 96\nheight = 64\n[[object]]\nmesh = "spot.obj"\n')
    (scenes / "broken.toml").write_text("[image\nwidth = 3\n")
    # no camera: framed by prepare; the truth must be seen through the same camera
    (scenes / "framed.toml").write_text('[image]\nwidth = 80\nheight = 64\n[[object]]\nprimitive = "icosphere"\n'
                                        'subdivisions = 4\nradius = 3.0\ntranslate = [1.0, 2.0, 0.0]\n')
    (d / "outside.toml").write_text('[[object]]\nprimitive = "icosphere"\n')
    (scenes / "link.toml").symlink_to(d / "outside.toml")  # a link out of the folder: refused too
    yield scenes
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="module")
def server(folder):
    proc, url = start_server([str(folder), "--lighting", str(ROOT / "examples" / "cel" / "cel.glsl")])
    yield url
    proc.terminate()
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    # the log: errors only, one line each, never a traceback (every bad request of these tests included)
    assert "Traceback" not in err, err
    assert err == "", err  # quiet: no access log, no warning; every bad request of these tests was a 4xx
    assert proc.returncode in (0, -15), err


def get(url, path):
    try:
        with urllib.request.urlopen(url.rstrip("/") + path, timeout=60) as r:
            return r.status, r.headers.get("Content-Type", ""), r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers.get("Content-Type", ""), e.read()


def q(**state) -> str:
    return urllib.parse.urlencode(state)


# ---------------------------------------------------------------------------
# the scenes, built here by hand
# ---------------------------------------------------------------------------


def lecture(level=2, size=256, ka=0.1, kd=0.7, ks=0.5, shininess=32.0) -> Scene:
    return Scene(image=Image(width=size, height=size, background=(0.03, 0.03, 0.05), srgb=True),
                 camera=Camera(eye=(0.0, 0.0, 3.2), fov_y=45.0),
                 objects=[Object(primitive="icosphere", params={"subdivisions": level, "radius": 1.0},
                                 material=Material(color=(0.8, 0.3, 0.2), ka=ka, kd=kd, ks=ks, shininess=shininess))])


def with_light(scene: Scene, u: float, v: float, kind="directional", ld=3.0) -> Scene:
    """The light the page places from (u, v) of the picture, for the lecture camera (eye on +z, fov 45, square).

    The camera's ray through (u, v) meets the sphere around the mesh (bounding-box centre, farthest vertex) at
    p; the light lies along the view's mirror direction at p.
    """
    P = prepare(scene).positions
    c = 0.5 * (P.min(axis=0) + P.max(axis=0))
    r = float(np.sqrt(((P - c) ** 2).sum(axis=1).max()))
    eye = np.array([0.0, 0.0, 3.2])
    t = math.tan(math.radians(22.5))
    d = np.array([u * t, v * t, -1.0])
    d /= np.linalg.norm(d)
    # |eye + s d - c|^2 = r^2, the nearer root
    b = float((eye - c) @ d)
    s = -b - math.sqrt(b * b - float((eye - c) @ (eye - c)) + r * r)
    p = eye + s * d
    n = (p - c) / r
    V = (eye - p) / np.linalg.norm(eye - p)
    L = 2.0 * float(n @ V) * n - V
    L /= np.linalg.norm(L)
    light = (Light(type="directional", direction=tuple(float(x) for x in -L)) if kind == "directional" else
             Light(type="point", position=tuple(float(x) for x in p + ld * r * L)))
    scene.lights = [light]
    return scene


def decode(b64: str) -> np.ndarray:
    import base64

    return np.asarray(PILImage.open(io.BytesIO(base64.b64decode(b64))).convert("RGB"))


def peak_at(s: np.ndarray) -> str:
    jj, ii = np.nonzero(s >= s.max() - 1e-6)
    return f"({ii.mean() + 0.5:.1f}, {jj.mean() + 0.5:.1f})"


def expected_numbers(renderer, scene, mode, **settings) -> dict:
    """Independently of the server: the metrics of Renderer.render's frames against the ray-cast truth."""
    f = renderer.render(scene, mode=mode, **settings)
    t = truth.render(scene.replace(**{k: v for k, v in settings.items() if k == "lighting"}))
    nospec = dataclasses.replace(scene, objects=[
        dataclasses.replace(o, material=dataclasses.replace(o.material, ks=0.0)) for o in scene.objects])
    g = renderer.render(nospec, mode=mode, **settings)
    both = (f.visibility >= 0) & t.mask
    return {
        "image": f.image,
        "shading.rmse": metrics.shading_error(f.color, t.color, both)["rmse"],
        "shading.max": metrics.shading_error(f.color, t.color, both)["max"],
        "highlight.peak_error": metrics.highlight(f.color.astype(np.float64) - g.color, t.specular)["peak_error"],
        "highlight.position_error": metrics.highlight(f.color.astype(np.float64) - g.color,
                                                      t.specular)["position_error"],
        # the peak: the centroid of the pixels within 1e-6 of the specular intensity's maximum (pixel centres)
        "highlight.peak_at": peak_at(metrics.luminance(f.color.astype(np.float64) - g.color)),
        "mach.slope_jump": metrics.mach_banding(metrics.luminance(f.color), f.visibility,
                                                metrics.luminance(t.color), valid=t.mask)["slope_jump"],
        "silhouette.pixels": metrics.silhouette_error(f.visibility >= 0, t.coverage)["pixels"],
    }


# ---------------------------------------------------------------------------
# HTTP, without a browser
# ---------------------------------------------------------------------------


def test_info_lists_models_scenes_presets(server):
    status, kind, body = get(server, "/api/info")
    assert status == 200 and kind.startswith("application/json")
    info = json.loads(body)
    names = [m["name"] for m in info["models"]]
    assert {"phong", "blinn-phong", "cel"} <= set(names)  # the user's model given with --lighting too
    assert info["scenes"] == ["lecture", "broken.toml", "framed.toml", "spot.toml"]  # not outside.toml nor spot.obj
    assert [p["name"] for p in info["presets"]] == [
        "highlight between vertices", "highlight on a vertex", "grazing light", "Mach bands on a coarse sphere",
        "polygonal silhouettes"]
    status, kind, body = get(server, "/")
    assert status == 200 and b"/static/app.js" in body
    for name in ("app.js", "style.css"):
        assert get(server, "/static/" + name)[0] == 200
    # nothing on the page comes from elsewhere: no address with a host in it
    for name in ("index.html", "app.js", "style.css"):
        text = (ROOT / "host" / "serve" / "static" / name).read_text()
        assert "http://" not in text and "https://" not in text and "//cdn" not in text


def test_picture_is_renderers_image_bit_for_bit(server, renderer):
    status, kind, body = get(server, "/api/image/gouraud.png?" + q(scene="lecture", level=1, lu=-0.25, lv=0.4,
                                                                    light="point", ld=2.5, ks=0.8, shin=12))
    assert status == 200 and kind == "image/png"
    got = np.asarray(PILImage.open(io.BytesIO(body)).convert("RGB"))
    scene = with_light(lecture(level=1, ks=0.8, shininess=12.0), -0.25, 0.4, "point", 2.5)
    want = renderer.render(scene, mode="gouraud").image
    assert got.shape == (256, 256, 3)
    assert np.array_equal(got, want)


def test_mesh_scene_against_reference(server, renderer, folder):
    status, _, body = get(server, "/api/frame?" + q(scene="spot.toml", size=96, mode="phong"))
    assert status == 200, body
    out = json.loads(body)
    assert out["base"] == "reference" and "truth" not in out["images"]
    want = renderer.render(Scene.load(folder / "spot.toml").replace(srgb=True, width=96, height=64), mode="phong")
    assert np.array_equal(decode(out["images"]["phong"]), want.image)
    # the GPU's fp32 against the float64 reference of the same mesh: within the precision's bound
    assert out["numbers"]["phong"]["shading"]["max"] < 1e-4
    assert out["numbers"]["phong"]["shading"]["pixels"] > 0.95 * int((want.visibility >= 0).sum())


def test_framed_scene_has_its_truth_through_the_same_camera(server, renderer, folder):
    code, _, body = get(server, "/api/frame?" + q(scene="framed.toml", size=80, mode="phong"))
    assert code == 200, body[:300]
    out = json.loads(body)
    assert out["base"] == "truth"
    want = renderer.render(Scene.load(folder / "framed.toml").replace(srgb=True), mode="phong")
    assert np.array_equal(decode(out["images"]["phong"]), want.image)
    # 5,120 faces under Phong: the truth agrees to within a few 8-bit steps where both cover the sphere
    assert out["numbers"]["phong"]["shading"]["rmse"] < 0.01
    assert out["numbers"]["phong"]["shading"]["pixels"] > 0.9 * int((want.visibility >= 0).sum())
    # a light placed by the page replaces the headlight too: one light
    code, _, body = get(server, "/api/frame?" + q(scene="framed.toml", size=80, light="directional", lu=0, lv=0))
    assert code == 200 and len(json.loads(body)["lights"]) == 1


@pytest.mark.parametrize("query, status, words", [
    ("size=5000", 400, "size: must be in 32..1024, got 5000"),
    ("level=99", 400, "level: must be in 0..8"),
    ("mode=wireframe", 400, "mode: must be one of flat, gouraud, phong"),
    ("model=nosuch", 400, "model: not a registered lighting model"),
    ("lu=nan", 400, "lu: must be in"),
    ("colour=red", 400, "colour: unknown setting"),
    ("samples=4&size=1024", 400, "samples: size x samples must be at most 2048"),
    ("scene=../outside.toml", 400, "scene: must be 'lecture' or the name of a .toml file"),
    ("scene=%2Fetc%2Fpasswd", 400, "scene: must be"),
    ("scene=outside.toml", 400, "scene: no scene file 'outside.toml' in the scene folder"),
    ("scene=link.toml", 400, "scene: no scene file 'link.toml' in the scene folder"),
    ("scene=broken.toml", 400, "broken.toml: TOML syntax error"),
    ("ld=0", 400, "ld: must be in 0.05..100, got 0"),
    ("scene=lecture&against=reference&size=64", 200, ""),
])
def test_bad_requests_answered_with_one_line(server, query, status, words):
    code, kind, body = get(server, "/api/frame?" + query)
    assert code == status, body[:300]
    if status != 200:
        assert kind.startswith("application/json")
        msg = json.loads(body)["error"]
        assert words in msg and "\n" not in msg and "Traceback" not in msg


def preset(server, name, size=128):
    info = json.loads(get(server, "/api/info")[2])
    st = next(p["state"] for p in info["presets"] if p["name"] == name)
    code, _, body = get(server, "/api/frame?" + q(**{**st, "size": size}))
    assert code == 200, body[:300]
    return st, json.loads(body)["numbers"]


def test_presets_reproduce_the_lecture(server):
    st, n = preset(server, "highlight between vertices")
    assert n["gouraud"]["highlight"]["area_lost"] == 1.0  # no vertex sees the highlight: all of it is lost
    assert n["gouraud"]["highlight"]["peak_error"] < -0.3 and abs(n["phong"]["highlight"]["peak_error"]) < 0.02
    st, n = preset(server, "highlight on a vertex")
    # the mirror point on a vertex: the vertex colour carries the peak, smeared over its triangles
    assert abs(n["gouraud"]["highlight"]["peak_error"]) < 0.05 and n["gouraud"]["highlight"]["area_gained"] > 0.2
    _, n = preset(server, "Mach bands on a coarse sphere")
    assert n["gouraud"]["mach"]["slope_jump"] > 3 * n["gouraud"]["mach"]["truth_slope_jump"]
    assert n["gouraud"]["highlight"] is None  # ks = 0: no highlight to measure
    _, coarse = preset(server, "polygonal silhouettes")
    # the same view at 1,280 faces: the outline follows the circle far better
    code, _, body = get(server, "/api/frame?" + q(level=3, size=128, mode="phong", lu=0.3, lv=0.3, ks=0.5))
    assert code == 200
    fine = json.loads(body)["numbers"]
    assert coarse["phong"]["silhouette"]["pixels"] > 3 * fine["phong"]["silhouette"]["pixels"]
    _, n = preset(server, "grazing light")
    assert n["flat"]["shading"]["rmse"] > 2 * n["phong"]["shading"]["rmse"]


def test_unknown_paths_are_404(server):
    for path in ("/nope", "/static/../pyproject.toml", "/static/secret.py", "/api/image/nope.png"):
        code, _, body = get(server, path)
        assert code == 404, path
        assert "Traceback" not in body.decode()


def test_many_pages_at_once_and_closed_ones(server):
    """Six websockets at once, each sending states faster than frames come: each gets its latest state drawn."""
    import aiohttp

    ws_url = server.replace("http://", "ws://").rstrip("/") + "/ws"

    async def page(i, close_early=False):
        async with aiohttp.ClientSession() as s:
            async with s.ws_connect(ws_url) as ws:
                for k in range(4):
                    await ws.send_str(json.dumps({"id": k, "state": {"size": 64, "lu": 0.1 * i, "lv": 0.05 * k}}))
                if close_early:
                    return None
                replies = []
                while True:
                    msg = json.loads((await ws.receive(timeout=120)).data)
                    replies.append(msg)
                    if msg["id"] == 3:
                        return replies

    async def main():
        return await asyncio.gather(*(page(i, close_early=i % 3 == 2) for i in range(6)))

    results = asyncio.run(main())
    for i, replies in enumerate(results):
        if replies is None:
            continue
        last = replies[-1]
        assert last["ok"], last
        assert last["state"]["lu"] == pytest.approx(0.1 * i) and last["state"]["lv"] == pytest.approx(0.15)
        # every earlier one was drawn or replaced by a newer one, never failed
        assert all(r["ok"] or r.get("superseded") for r in replies)
    # the server still answers after pages closed with frames waiting, and has forgotten them
    assert get(server, "/api/frame?" + q(size=64))[0] == 200
    stats = json.loads(get(server, "/api/info")[2])["server"]
    assert stats["pages"] == 0 and stats["waiting"] == 0
    assert stats["superseded"] > 0  # states sent faster than frames came were replaced, not queued


def test_bad_websocket_messages(server):
    import aiohttp

    ws_url = server.replace("http://", "ws://").rstrip("/") + "/ws"

    async def main():
        async with aiohttp.ClientSession() as s:
            async with s.ws_connect(ws_url) as ws:
                out = []
                for text in ("not json", json.dumps([1, 2]), json.dumps({"id": 7, "state": {"size": "big"}})):
                    await ws.send_str(text)
                    out.append(json.loads((await ws.receive(timeout=60)).data))
                return out

    a, b, c = asyncio.run(main())
    assert a["status"] == 400 and a["error"] == "message: not JSON"
    assert b["status"] == 400 and "must be an object" in b["error"]
    assert c["id"] == 7 and c["status"] == 400 and c["error"] == "size: must be an integer, got 'big'"


def test_frames_while_dragging_leave_the_highlight_out(server, renderer):
    import aiohttp

    ws_url = server.replace("http://", "ws://").rstrip("/") + "/ws"
    state = {"size": 64, "level": 1, "lu": 0.2, "lv": 0.1}

    async def main():
        async with aiohttp.ClientSession() as s:
            async with s.ws_connect(ws_url, max_msg_size=0) as ws:
                out = []
                for quick in (True, False):
                    await ws.send_str(json.dumps({"id": 1, "state": state, "quick": quick}))
                    out.append(json.loads((await ws.receive(timeout=120)).data))
                return out

    quick, full = asyncio.run(main())
    assert quick["ok"] and full["ok"] and quick["quick"] and not full["quick"]
    assert all(quick["numbers"][m]["highlight"] is None for m in ("flat", "gouraud", "phong"))
    assert all(full["numbers"][m]["highlight"]["peak_error"] is not None for m in ("flat", "gouraud", "phong"))
    # the pictures and the other numbers are the same either way
    assert quick["images"] == full["images"]
    assert quick["numbers"]["phong"]["shading"] == full["numbers"]["phong"]["shading"]
    scene = with_light(lecture(level=1, size=64), 0.2, 0.1)
    assert np.array_equal(decode(quick["images"]["phong"]), renderer.render(scene, mode="phong").image)


def test_which_hosts_are_warned_about():
    from polyshade.serve.app import _loopback

    assert all(_loopback(h) for h in ("127.0.0.1", "127.0.0.2", "::1", "localhost"))
    assert not any(_loopback(h) for h in ("0.0.0.0", "::", "192.168.1.10", "example.org"))


def test_command_line(folder):
    # another host than loopback: a warning (and it still listens)
    proc, url = start_server(["--host", "0.0.0.0"])
    try:
        assert url.startswith("http://0.0.0.0:")
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert "warning: listening on 0.0.0.0" in err
    for args, words in ((["/no/such/folder"], "no such scene file or folder"),
                        ([str(folder / "broken.toml")], "TOML syntax error"),
                        (["--port", "70000"], "--port: must be in 0..65535")):
        r = subprocess.run([sys.executable, "-m", "polyshade", "serve", *args], cwd=ROOT, capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr


# ---------------------------------------------------------------------------
# the page, in headless Chromium
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser():
    if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
        pytest.fail("chromium and chromium-driver are not installed (setup.sh installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="polyshade-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--window-size=1500,1000"):
        opts.add_argument(a)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


def wait(driver, script, timeout=60.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = driver.execute_script(script)
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {script}; page error: "
                         f"{driver.execute_script('return window.polyshade && window.polyshade.lastError')}")


def frames(driver) -> int:
    return driver.execute_script("return window.polyshade ? window.polyshade.frames : 0")


def settled(driver, after: int):
    """Wait for a frame past ``after`` with nothing more in flight or waiting; the URL's state, as floats."""
    wait(driver, f"return window.polyshade.frames > {after} && window.polyshade.inFlight === null "
                 f"&& !window.polyshade.waiting")
    return dict(urllib.parse.parse_qsl(urllib.parse.urlparse(driver.current_url).query))


def canvas_pixels(driver, name) -> np.ndarray:
    data = driver.execute_script(
        f"const c = document.getElementById('pic-{name}'); const d = c.getContext('2d').getImageData(0, 0, c.width, "
        f"c.height); return [c.width, c.height, Array.from(d.data)];")
    w, h, px = data
    return np.array(px, np.uint8).reshape(h, w, 4)[:, :, :3]


def test_page_drag_mode_model_match_renderer(server, browser, renderer):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    d = browser
    d.get(server + "?" + q(scene="lecture", level=1, mode="gouraud", ks=0.6, shin=24))
    state = settled(d, 0)
    assert state["level"] == "1"

    # drag on the Phong picture: the light follows the pointer
    n = frames(d)
    stack = d.find_element(By.CSS_SELECTOR, "#fig-phong .stack")
    ActionChains(d, duration=50).move_to_element_with_offset(stack, -60, -50).click_and_hold().move_by_offset(20, 10) \
        .release().perform()
    state = settled(d, n)
    u, v = float(state["lu"]), float(state["lv"])
    half = stack.rect["width"] / 2  # the picture as shown, in CSS pixels
    # the pointer ended 40 px left of and 40 px above the centre of the picture
    assert u == pytest.approx(-40 / half, abs=0.01) and v == pytest.approx(40 / half, abs=0.01)

    # a long drag: the page keeps one state in flight and sends only the latest, so frames come for far
    # fewer positions than the pointer passed, and the last position is drawn
    n = frames(d)
    chain = ActionChains(d, duration=40).move_to_element_with_offset(stack, -40, -40).click_and_hold()
    for _ in range(24):
        chain = chain.move_by_offset(2, 2)
    chain.release().perform()
    state = settled(d, n)
    assert frames(d) - n < 12
    assert float(state["lu"]) == pytest.approx(8 / half, abs=0.01) and float(state["lv"]) == pytest.approx(
        -8 / half, abs=0.01)
    assert d.execute_script("return window.polyshade.last.state.lu") == float(state["lu"])
    u, v = float(state["lu"]), float(state["lv"])

    # switch the selected mode and the lighting model
    n = frames(d)
    Select(d.find_element(By.CSS_SELECTOR, "select[data-key=mode]")).select_by_value("phong")
    state = settled(d, n)
    n = frames(d)
    Select(d.find_element(By.CSS_SELECTOR, "select[data-key=model]")).select_by_value("blinn-phong")
    state = settled(d, n)
    assert state["mode"] == "phong" and state["model"] == "blinn-phong"
    last = d.execute_script("return window.polyshade.last")
    assert last["state"]["lu"] == u and last["state"]["model"] == "blinn-phong"

    scene = with_light(lecture(level=1, ks=0.6, shininess=24.0), u, v).replace(lighting="blinn-phong")
    for mode in ("flat", "gouraud", "phong"):
        want = expected_numbers(renderer, scene, mode)
        # the PNG the page received, and the canvas it drew it on
        assert np.array_equal(decode(last["images"][mode]), want["image"]), mode
        assert np.array_equal(canvas_pixels(d, mode), want["image"]), mode
        # the numbers shown: their full values and their text (the float64 truth sees the light this test placed,
        # equal to the page's to the last bits of its direction: 1e-12 apart at most)
        cell = d.find_element(By.CSS_SELECTOR, f"td[data-mode={mode}][data-metric='highlight.peak_at']")
        assert cell.text == want["highlight.peak_at"], mode
        for metric in ("shading.rmse", "shading.max", "highlight.peak_error", "highlight.position_error",
                       "mach.slope_jump", "silhouette.pixels"):
            cell = d.find_element(By.CSS_SELECTOR, f"td[data-mode={mode}][data-metric='{metric}']")
            assert float(cell.get_attribute("data-value")) == pytest.approx(want[metric], rel=1e-9, abs=1e-12), \
                (mode, metric)
            digits = {"shading.rmse": 5, "shading.max": 4, "highlight.peak_error": 4, "highlight.position_error": 2,
                      "mach.slope_jump": 5, "silhouette.pixels": 1}[metric]
            assert cell.text == f"{want[metric]:.{digits}f}", (mode, metric)
    t = truth.render(scene)
    assert np.array_equal(decode(last["images"]["truth"]), np.floor(255 * np.clip(
        np.where(t.color <= 0.0031308, 12.92 * t.color, 1.055 * np.power(np.maximum(t.color, 0.0031308), 1 / 2.4)
                 - 0.055), 0, 1) + 0.5).astype(np.uint8))
    # mesh edges: the overlay marks the pixels whose visible triangle differs from the right or lower neighbour's
    n = frames(d)
    d.find_element(By.CSS_SELECTOR, "input[data-key=edges]").click()
    state = settled(d, n)
    assert state["edges"] == "1"
    overlay = d.find_element(By.ID, "edges-gouraud")
    assert overlay.is_displayed() and not d.find_element(By.ID, "edges-truth").is_displayed()
    ids = renderer.render(scene, mode="phong").visibility
    mark = np.zeros(ids.shape, bool)
    mark[:, :-1] |= ids[:, :-1] != ids[:, 1:]
    mark[:-1, :] |= ids[:-1, :] != ids[1:, :]
    mark &= ids >= 0
    alpha = np.asarray(PILImage.open(io.BytesIO(__import__("base64").b64decode(
        d.execute_script("return window.polyshade.last.images.edges")))).convert("RGBA"))[:, :, 3]
    assert np.array_equal(alpha > 0, mark) and 200 < mark.sum() < 20000

    # the page shows its frame rate and each stage's time
    assert "frames/s" in d.find_element(By.ID, "fps").text
    stages = d.find_element(By.ID, "stages").text
    for stage in ("render", "truth", "metrics", "encode"):
        assert stage in stages


def test_page_shows_bad_request(server, browser):
    from selenium.webdriver.common.by import By

    d = browser
    d.get(server + "?size=5000")
    wait(d, "return window.polyshade && window.polyshade.lastError")
    box = d.find_element(By.ID, "error")
    assert box.is_displayed() and box.text == "400 size: must be in 32..1024, got 5000"
    # a good state clears it
    d.get(server + "?size=64")
    settled(d, 0)
    assert not d.find_element(By.ID, "error").is_displayed()
    # a broken scene file of the folder: its own line
    d.get(server + "?scene=broken.toml")
    wait(d, "return window.polyshade && window.polyshade.lastError")
    assert "broken.toml: TOML syntax error" in d.find_element(By.ID, "error").text


def test_preset_and_shared_link(server, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    d = browser
    d.get(server + "?size=128")
    settled(d, 0)
    n = frames(d)
    Select(d.find_element(By.ID, "preset")).select_by_visible_text("highlight between vertices")
    state = settled(d, n)
    assert state["mode"] == "gouraud" and state["level"] == "2"
    numbers = d.execute_script("return window.polyshade.last.numbers")
    # the lecture's point: Gouraud loses the highlight between vertices, Phong keeps it
    assert numbers["gouraud"]["highlight"]["peak_error"] < -0.2
    assert abs(numbers["phong"]["highlight"]["peak_error"]) < 0.02
    # the link reloads the same view
    link = d.find_element(By.ID, "share").get_attribute("href")
    d.get(link)
    again = settled(d, 0)
    assert again == state
    again_numbers = d.execute_script("return window.polyshade.last.numbers")
    for m in ("flat", "gouraud", "phong"):
        assert again_numbers[m]["shading"] == numbers[m]["shading"]
        assert again_numbers[m]["highlight"] == numbers[m]["highlight"]


def test_several_tabs_at_once(server, browser):
    d = browser
    first = d.current_window_handle
    tabs = []
    for i in range(3):
        d.switch_to.new_window("tab")
        d.get(server + "?" + q(size=64, lu=0.2 * i, lv=-0.1))
        tabs.append(d.current_window_handle)
    for i, tab in enumerate(tabs):
        d.switch_to.window(tab)
        settled(d, 0)
        last = d.execute_script("return [window.polyshade.lastError, window.polyshade.last.state.lu]")
        assert last == [None, pytest.approx(0.2 * i)]
    for tab in tabs:  # closing the tabs closes their websockets: the server forgets them
        d.switch_to.window(tab)
        d.close()
    d.switch_to.window(first)
    t0 = time.time()
    while json.loads(get(server, "/api/info")[2])["server"]["pages"] > 1 and time.time() - t0 < 20:
        time.sleep(0.1)
    assert json.loads(get(server, "/api/info")[2])["server"]["pages"] == 1  # the first tab's page only
