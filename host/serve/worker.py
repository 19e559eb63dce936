"""The render thread: one Renderer for the server's life, fed the latest state of each page.

A Renderer is used from one thread only: this one, which also makes and
closes it. Pages hand work over with ``submit(client, work, done)``; each
client (a websocket, or one HTTP request) has at most one job waiting, and
a newer one replaces it (its ``done`` is called with ``None``: superseded),
so a page dragging the light is shown the latest position, not a backlog.
Clients are served in turn, oldest waiting first. ``forget(client)``
drops a closed page's waiting job. ``done(result, error)`` is called from
this thread; the server turns it into an event-loop callback.
"""

from __future__ import annotations

import threading
from collections import OrderedDict


class Busy(Exception):
    """Too many clients are waiting."""


class RenderWorker:
    def __init__(self, make_renderer, max_waiting: int = 64):
        self._make = make_renderer
        self._max = max_waiting
        self._jobs: OrderedDict = OrderedDict()  # client -> (work, done), oldest first
        self._cv = threading.Condition()
        self._stop = False
        self._ready = threading.Event()
        self.start_error: BaseException | None = None
        self.renderer = None  # touched only by the render thread
        self.rendered = 0  # jobs run
        self.superseded = 0  # jobs replaced by a newer one before they ran
        self._thread = threading.Thread(target=self._run, name="polyshade-render", daemon=True)

    def start(self, timeout: float = 120.0):
        """Start the thread and wait until its Renderer exists; re-raises what making it raised."""
        self._thread.start()
        self._ready.wait(timeout)
        if self.start_error is not None:
            raise self.start_error

    def submit(self, client, work, done) -> None:
        """Queue ``work(renderer) -> result`` for ``client``; ``done(result, error)`` is called when it ran."""
        with self._cv:
            if self._stop:
                raise Busy("the server is stopping")
            old = self._jobs.pop(client, None)
            if old is None and len(self._jobs) >= self._max:
                raise Busy(f"{len(self._jobs)} pages are waiting for frames; try again")
            self._jobs[client] = (work, done)
            self._cv.notify()
        if old is not None:
            self.superseded += 1
            old[1](None, None)

    def forget(self, client) -> None:
        """Drop ``client``'s waiting job, if any (a closed page)."""
        with self._cv:
            self._jobs.pop(client, None)

    def waiting(self) -> int:
        with self._cv:
            return len(self._jobs)

    def stop(self, timeout: float = 30.0) -> None:
        with self._cv:
            self._stop = True
            jobs = list(self._jobs.values())
            self._jobs.clear()
            self._cv.notify_all()
        for _, done in jobs:
            done(None, None)
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _run(self):
        try:
            self.renderer = self._make()
        except BaseException as exc:  # reported by start()
            self.start_error = exc
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                with self._cv:
                    while not self._jobs and not self._stop:
                        self._cv.wait()
                    if self._stop:
                        return
                    _, (work, done) = self._jobs.popitem(last=False)
                try:
                    result = work(self.renderer)
                except Exception as exc:  # handed to the page as a message, never raised here
                    done(None, exc)
                else:
                    done(result, None)
                self.rendered += 1
        finally:
            self.renderer.close()
