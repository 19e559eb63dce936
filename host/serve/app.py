"""The web server of ``polyshade serve``: the page, its JSON API and its websocket (aiohttp).

    GET /                       the page (static/index.html, app.js, style.css)
    GET /api/info               scenes, lighting models, modes, presets, bounds, the default state
    GET /api/frame?STATE        one state rendered: pictures (PNG, base64), numbers, stage times (JSON)
    GET /api/image/NAME.png?STATE   one picture of it: flat, gouraud, phong, truth, error, edges
    GET /ws                     websocket: the page sends {"id", "state"[, "quick"]}, gets the same JSON as
                                /api/frame ("quick": true leaves the highlight numbers out, while dragging)

A bad request is answered 400 (404 for an unknown path or picture) with
``{"error": "one line"}``; a server with too many waiting pages 503; a
device failure 500 with its one line. No traceback reaches the page or the
log: errors are logged as one line, and there is no access log unless
asked for.
"""

from __future__ import annotations

import asyncio
import base64
import itertools
import json
import logging
import sys
import time
from pathlib import Path

from aiohttp import WSMsgType, web

from polyshade.errors import DeviceError, InputError, PolyshadeError
from polyshade.serve import state as states
from polyshade.serve.view import render_view
from polyshade.serve.worker import Busy, RenderWorker
from polyshade.shading import models
from polyshade.shading.modes import BACKENDS, INTERPOLATIONS, LABELS, MODE_NAMES, PRECISIONS, RASTERS

STATIC = Path(__file__).resolve().parent / "static"
STATIC_FILES = {"index.html": "text/html", "app.js": "text/javascript", "style.css": "text/css"}
PICTURES = (*MODE_NAMES, "truth", "error", "edges")
LOOPBACK = ("127.0.0.1", "localhost", "::1")
MAX_MESSAGE = 1 << 16  # bytes of one websocket message from a page

log = logging.getLogger("polyshade.serve")


def _status(exc: BaseException) -> tuple[int, str]:
    """(HTTP status, one line) for an error raised while handling a request."""
    if isinstance(exc, Busy):
        return 503, str(exc)
    if isinstance(exc, InputError):
        return 400, str(exc)
    if isinstance(exc, DeviceError):
        return 500, f"device: {exc}"
    if isinstance(exc, PolyshadeError):
        return 500, str(exc)
    return 500, f"internal error ({type(exc).__name__}: {str(exc)[:200]})"


class Server:
    """The scene folder, the render thread and the aiohttp application around them."""

    def __init__(self, folder, default_scene: str = states.LECTURE, make_renderer=None, access_log: bool = False):
        self.folder = states.SceneFolder(folder)
        if default_scene not in self.folder.names():
            raise InputError(f"{default_scene}: not a scene file of {self.folder.folder}")
        self.default = states.State(scene=default_scene)
        if make_renderer is None:
            from polyshade.render.renderer import Renderer

            def make_renderer():
                return Renderer(keep_scenes=24)
        self.worker = RenderWorker(make_renderer)
        self.access_log = access_log
        self._geometry: dict = {}
        self._truths: dict = {}
        self._ids = itertools.count()
        self.presets = states.presets()
        self.pages = 0  # websockets open now

    # -- work done in the render thread ----------------------------------------

    def _prepare_geometry(self, scene):
        import dataclasses

        from polyshade.scene.prepare import prepare

        key = repr(dataclasses.replace(scene, lights=[]).render) + repr(scene.objects) + repr(scene.camera) + \
            repr(scene.image)
        hit = self._geometry.get(key)
        if hit is None:
            prep = prepare(scene)
            hit = (prep, *states.geometry(prep))
            self._geometry[key] = hit
            while len(self._geometry) > 8:
                self._geometry.pop(next(iter(self._geometry)))
        return hit

    def _work(self, st: states.State, queued: float, quick: bool = False):
        def work(renderer):
            t0 = time.perf_counter()
            scene = states.build(st, self.folder, self._prepare_geometry)
            built = time.perf_counter()
            out = render_view(renderer, scene, st, self._truths, quick=quick)
            out["stages_ms"] = {"queue": 1e3 * (t0 - queued), "scene": 1e3 * (built - t0), **out["stages_ms"]}
            out["server_ms"] = 1e3 * (time.perf_counter() - t0)
            out["state"] = st.to_dict()
            return out
        return work

    async def _render(self, st: states.State, client=None, quick: bool = False) -> dict | None:
        """Render ``st`` on the render thread; None when a newer request of ``client`` replaced it."""
        loop = asyncio.get_running_loop()
        fut = loop.create_future()

        def done(result, error):
            def settle():
                if not fut.done():
                    if error is not None:
                        fut.set_exception(error)
                    else:
                        fut.set_result(result)
            loop.call_soon_threadsafe(settle)

        client = client if client is not None else ("http", next(self._ids))
        self.worker.submit(client, self._work(st, time.perf_counter(), quick), done)
        return await fut

    # -- HTTP ---------------------------------------------------------------------

    def info(self) -> dict:
        return {
            "scenes": self.folder.names(),
            "models": [{"name": n, "description": m.description} for n, m in models.registered().items()],
            "modes": [{"name": m, "label": LABELS[m]} for m in MODE_NAMES],
            "precisions": list(PRECISIONS), "interpolations": list(INTERPOLATIONS), "rasters": list(RASTERS),
            "backends": list(BACKENDS), "lights": list(states.LIGHTS), "against": list(states.AGAINST),
            "presets": self.presets,
            "bounds": {"size": [states.MIN_SIZE, states.MAX_SIZE], "samples": [1, states.MAX_SAMPLES],
                       "level": [0, max(states.MAX_LEVEL.values())], "sampled": states.MAX_SAMPLED},
            "default": self.default.to_dict(),
            # pages open now, frames waiting, frames rendered and replaced by a newer state before they ran
            "server": {"pages": self.pages, "waiting": self.worker.waiting(), "rendered": self.worker.rendered,
                       "superseded": self.worker.superseded},
        }

    def _state(self, query) -> states.State:
        values = {**self.default.to_dict(), **dict(query)}
        return states.parse(values)

    async def page(self, request):
        return self._static("index.html")

    async def static(self, request):
        name = request.match_info["name"]
        if name not in STATIC_FILES:
            return _error(404, f"no such file: /static/{name[:60]}")
        return self._static(name)

    def _static(self, name):
        return web.Response(body=(STATIC / name).read_bytes(), content_type=STATIC_FILES[name],
                            headers={"Cache-Control": "no-cache"})

    async def api_info(self, request):
        return web.json_response(self.info())

    async def api_frame(self, request):
        try:
            out = await self._render(self._state(request.query))
        except Exception as exc:
            return self._failed(exc, request.path_qs)
        return web.json_response(out)

    async def api_image(self, request):
        name = request.match_info["name"]
        if name not in PICTURES:
            return _error(404, f"no such picture {name[:40]!r} (one of {', '.join(PICTURES)})")
        try:
            out = await self._render(self._state(request.query))
        except Exception as exc:
            return self._failed(exc, request.path_qs)
        if name not in out["images"]:
            return _error(404, f"{name}: this scene has no such picture (it has no analytic surface)")
        return web.Response(body=base64.b64decode(out["images"][name]), content_type="image/png")

    def _failed(self, exc, what):
        status, message = _status(exc)
        if status >= 500:
            log.error("polyshade serve: %s: %s", what[:200], message)
        return _error(status, message)

    # -- websocket -----------------------------------------------------------------

    async def websocket(self, request):
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE, heartbeat=30.0)
        await ws.prepare(request)
        client = ("ws", next(self._ids))
        self.pages += 1
        replies: asyncio.Queue = asyncio.Queue()
        sender = asyncio.create_task(self._send(ws, replies))
        tasks = set()
        try:
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    if msg.type == WSMsgType.BINARY:
                        replies.put_nowait({"ok": False, "status": 400, "error": "messages must be JSON text"})
                    continue
                task = asyncio.create_task(self._answer(msg.data, client, replies))
                tasks.add(task)
                task.add_done_callback(tasks.discard)
        finally:
            self.pages -= 1
            self.worker.forget(client)  # a closed page's waiting frame is not rendered
            for task in tasks:
                task.cancel()
            replies.put_nowait(None)
            await sender
        return ws

    async def _answer(self, text, client, replies):
        rid = None
        try:
            try:
                msg = json.loads(text)
            except ValueError:
                raise InputError("message: not JSON") from None
            if not isinstance(msg, dict):
                raise InputError("message: must be an object {id, state}")
            rid = msg.get("id")
            if not isinstance(msg.get("state", {}), dict):
                raise InputError("state: must be an object of settings")
            st = self._state(msg.get("state", {}))
            # "quick": true while the light is dragged: no highlight numbers, half the renders
            out = await self._render(st, client, quick=msg.get("quick") is True)
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            status, message = _status(exc)
            if status >= 500:
                log.error("polyshade serve: websocket: %s", message)
            replies.put_nowait({"id": rid, "ok": False, "status": status, "error": message})
            return
        if out is None:
            replies.put_nowait({"id": rid, "ok": False, "superseded": True})
        else:
            replies.put_nowait({"id": rid, "ok": True, **out})

    @staticmethod
    async def _send(ws, replies):
        while True:
            reply = await replies.get()
            if reply is None:
                return
            if ws.closed:
                continue
            try:
                await ws.send_str(json.dumps(reply))
            except (ConnectionError, RuntimeError):  # the page went away meanwhile
                pass

    # -- the application ------------------------------------------------------------

    def app(self) -> web.Application:
        app = web.Application(middlewares=[_errors_middleware], client_max_size=1 << 16)
        app.router.add_get("/", self.page)
        app.router.add_get("/static/{name}", self.static)
        app.router.add_get("/api/info", self.api_info)
        app.router.add_get("/api/frame", self.api_frame)
        app.router.add_get("/api/image/{name}.png", self.api_image)
        app.router.add_get("/ws", self.websocket)
        app.router.add_get("/favicon.ico", lambda request: web.Response(status=204))
        return app


def _error(status: int, message: str):
    return web.json_response({"error": message}, status=status)


@web.middleware
async def _errors_middleware(request, handler):
    try:
        return await handler(request)
    except web.HTTPException as exc:
        if exc.status < 400:
            raise
        text = {404: f"no such page: {request.path[:100]}", 405: f"method {request.method} not allowed here"}
        return _error(exc.status, text.get(exc.status, exc.reason))
    except asyncio.CancelledError:
        raise
    except Exception as exc:
        status, message = _status(exc)
        log.error("polyshade serve: %s: %s", request.path[:200], message)
        return _error(status, message)


def _quiet_logging(access_log: bool):
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    log.propagate = False
    # aiohttp's own loggers: errors only, one line each (no tracebacks)
    for name in ("aiohttp.server", "aiohttp.web", "aiohttp.websocket", "asyncio"):
        lg = logging.getLogger(name)
        lg.handlers[:] = [_OneLine()]
        lg.propagate = False
        lg.setLevel(logging.ERROR)
    if access_log:
        acc = logging.getLogger("aiohttp.access")
        acc.addHandler(handler)
        acc.setLevel(logging.INFO)
        acc.propagate = False


class _OneLine(logging.Handler):
    """A log record as one line on stderr, its exception named but not traced."""

    def emit(self, record):
        msg = record.getMessage().splitlines()[0] if record.getMessage() else ""
        if record.exc_info and record.exc_info[1] is not None:
            msg += f" ({type(record.exc_info[1]).__name__}: {str(record.exc_info[1])[:200]})"
        try:
            print(f"polyshade serve: {msg}", file=sys.stderr, flush=True)
        except (OSError, ValueError):
            pass


def _loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (localhost, 127.0.0.0/8, ::1)."""
    import ipaddress

    if host in LOOPBACK:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def serve(folder, default_scene: str, host: str = "127.0.0.1", port: int = 8765, access_log: bool = False,
          make_renderer=None, announce=print) -> int:
    """Run the server until interrupted; ``announce(line)`` is told its address once it listens."""
    _quiet_logging(access_log)
    server = Server(folder, default_scene, make_renderer, access_log)
    if not _loopback(host):
        print(f"polyshade serve: warning: listening on {host}, not only this machine: anyone who can reach it "
              f"can use the page and its renderer", file=sys.stderr, flush=True)
    server.worker.start()
    # the default view drawn once at start: its shaders are compiled before the first page asks for them
    server.worker.submit(("warm-up", 0), server._work(server.default, time.perf_counter()), lambda *_: None)

    async def main():
        runner = web.AppRunner(server.app(), access_log=logging.getLogger("aiohttp.access") if access_log else None,
                               handle_signals=True)
        await runner.setup()
        site = web.TCPSite(runner, host, port)
        try:
            await site.start()
        except OSError as exc:
            await runner.cleanup()
            raise InputError(f"--port {port}: cannot listen on {host}: {exc.strerror or exc}") from None
        bound = site._server.sockets[0].getsockname()
        shown = f"[{bound[0]}]" if ":" in bound[0] else bound[0]
        announce(f"polyshade serve: http://{shown}:{bound[1]}/  (Ctrl-C stops)")
        try:
            await asyncio.Event().wait()
        finally:
            await runner.cleanup()

    try:
        asyncio.run(main())
    except (KeyboardInterrupt, web.GracefulExit):
        pass
    finally:
        server.worker.stop()
    return 0
