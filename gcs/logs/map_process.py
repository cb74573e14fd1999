"""The map picture drawn in a child process while this one plans.

``gcs plan`` spends about a third of its time on the map: importing
matplotlib and drawing a city of hundreds of buildings, and neither needs the
route. So a forked child (it inherits the loaded obstacles; nothing is
pickled) imports matplotlib and draws the city while the parent plans, then
waits for the route, adds it, writes the PNG and says so; the parent waits
for that answer, so the picture is on disk when the command returns, the same
picture as one drawn in line (:class:`gcs.logs.mapplot.CityMap` does both).
The standard library's ``multiprocessing`` (fork context, a pipe) runs the
child; where fork is unavailable the map is drawn in line. Ctrl-C is the
parent's: the child ignores it and ends when the parent closes the pipe,
which it does on every way out (:meth:`BackgroundMap.close`), without a
picture when nothing was planned, as in line.
"""

from __future__ import annotations

import multiprocessing
import signal
import sys
from collections.abc import Sequence
from pathlib import Path

RESULT_TIMEOUT_S = 300.0
"""Longest wait for the picture after the route is handed over (a 5 000-building city: about 2 s)."""


class MapError(RuntimeError):
    """The child could not draw or write the picture (the message says why)."""


def _child(conn, obstacles) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and closes the pipe
    city, error = None, None
    try:
        from gcs.logs.mapplot import CityMap

        city = CityMap(obstacles)
    except Exception as e:  # reported when the parent asks for the picture
        error = f"{type(e).__name__}: {e}"
    try:
        path, kwargs = conn.recv()
    except EOFError:  # nothing was planned: no picture
        return
    if city is not None:
        try:
            city.save(path, **kwargs)
        except Exception as e:
            error = f"{type(e).__name__}: {e}"
    conn.send(error)
    conn.close()


class BackgroundMap:
    """:class:`gcs.logs.mapplot.CityMap`'s two steps, the first started now in a child process."""

    def __init__(self, obstacles: Sequence):
        self._proc = self._conn = None
        self._inline = None
        self._path: Path | None = None
        if "fork" not in multiprocessing.get_all_start_methods():
            from gcs.logs.mapplot import CityMap

            self._inline = CityMap(obstacles)
            return
        ctx = multiprocessing.get_context("fork")
        for stream in (sys.stdout, sys.stderr):  # nothing buffered is written twice
            stream.flush()
        self._conn, child_end = ctx.Pipe()
        self._proc = ctx.Process(target=_child, args=(child_end, tuple(obstacles)), daemon=True,
                                 name="gcs-map")
        self._proc.start()
        child_end.close()

    def save(self, path: str | Path, **kwargs) -> Path:
        """Add the route (``CityMap.save``'s keywords) and write the PNG; returns when it is written."""
        self.submit(path, **kwargs)
        return self.result()

    def submit(self, path: str | Path, **kwargs) -> None:
        """Hand over the route and return at once (the caller writes its other files meanwhile);
        :meth:`result` waits for the picture."""
        self._path = Path(path)
        if self._inline is not None:
            self._inline.save(path, **kwargs)
            return
        try:
            self._conn.send((str(path), kwargs))
        except (BrokenPipeError, ConnectionResetError):
            pass  # the child is gone: result() says so

    def result(self) -> Path:
        """The written picture's path, once it is written; :class:`MapError` if it could not be."""
        if self._inline is not None:
            return self._path
        try:
            if self._conn.poll(RESULT_TIMEOUT_S):
                error = self._conn.recv()
            else:  # never hang a command on its picture
                error = f"not drawn within {RESULT_TIMEOUT_S:.0f} s"
        except (EOFError, ConnectionResetError):
            self._proc.join(timeout=10.0)
            error = f"the drawing process ended unexpectedly (exit code {self._proc.exitcode})"
        finally:
            self.close()
        if error is not None:
            raise MapError(f"map picture {self._path}: {error}")
        return self._path

    def close(self) -> None:
        """End the child: once a route was submitted it is let finish its picture (no half-written
        file); otherwise (nothing planned) it is stopped at once. Safe to call again."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._proc is not None:
            self._proc.join(timeout=10.0 if self._path is not None else 0.0)  # a timed-out child: stopped
            if self._proc.is_alive():
                self._proc.terminate()
                self._proc.join()
            self._proc = None

    def __enter__(self) -> BackgroundMap:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
