"""Progress of the long commands, on stderr: a bar with count, rate and time left on a terminal
(tqdm, a small, well-kept library, rather than a hand-made bar), plain lines elsewhere (a log or
CI), nothing with --quiet.
"""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "check-model", quiet) as p: ... p.update()`` once per unit of work."""

    PLAIN_EVERY_S = 5.0  # a plain line at most this often, and at the end

    def __init__(self, total: int, what: str, quiet: bool = False, unit: str = "run"):
        self.total, self.what, self.quiet = int(total), what, quiet
        self.done, self.t0, self.last = 0, time.perf_counter(), 0.0
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, desc=what, unit=unit, file=sys.stderr, leave=False,
                            dynamic_ncols=True)

    def update(self, n: int = 1):
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif not self.quiet:
            now = time.perf_counter() - self.t0
            if now - self.last >= self.PLAIN_EVERY_S and self.done < self.total:
                self.last = now
                print(self.line(now), file=sys.stderr, flush=True)

    def line(self, elapsed: float) -> str:
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        return (f"{self.what}: {self.done}/{self.total} ({100 * self.done / max(self.total, 1):.0f}%), "
                f"{rate:.2f}/s, {elapsed:.0f} s so far, about {left:.0f} s left")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        if not self.quiet:
            elapsed = time.perf_counter() - self.t0
            print(f"{self.what}: {self.done}/{self.total} in {elapsed:.1f} s", file=sys.stderr, flush=True)


class Ticker:
    """``with Ticker("render phong", quiet): ...``: a work of unknown length that lasts past ``after``
    seconds is shown on stderr (elapsed seconds; on a terminal one line rewritten, elsewhere a line
    every PLAIN_EVERY_S), so that a long render is never silent."""

    def __init__(self, what: str, quiet: bool = False, after: float = 2.0):
        import threading

        self.what, self.quiet, self.after = what, quiet, after
        self.t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.shown = False

    def _run(self):
        if self._stop.wait(self.after):
            return
        tty = sys.stderr.isatty()
        while True:
            self.shown = True
            elapsed = time.perf_counter() - self.t0
            line = f"{self.what}: {elapsed:.0f} s"
            print(("\r" + line) if tty else line, end="" if tty else "\n", file=sys.stderr, flush=True)
            if self._stop.wait(1.0 if tty else Progress.PLAIN_EVERY_S):
                return

    def __enter__(self):
        if not self.quiet:
            self._thread.start()
        return self

    def stop(self):
        """No more elapsed-time lines (something else reports the progress now)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def __exit__(self, *exc):
        self.stop()
        if self.shown:
            end = "\n" if sys.stderr.isatty() else ""
            print(f"{end}{self.what}: done in {time.perf_counter() - self.t0:.1f} s", file=sys.stderr, flush=True)
