"""``gcs demo``: start a ``sitl`` vehicle process on 127.0.0.1 and fly the reference route on it.

The vehicle is a separate process started with ``--listen udpin:127.0.0.1:0``
(the OS picks a free port, so demos and tests never collide); it prints the
address it bound on stdout, which we read (bounded wait), then connect out to
it as any ground station does. The process is always stopped, also on
errors and Ctrl-C; its output is kept in the output folder (``sitl.log``).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

PORT_RE = re.compile(r"listening on udpin:[^\s:]+:(\d+)")


class SitlError(RuntimeError):
    """The vehicle process did not start or did not say where it listens."""


class SitlLauncher:
    """A ``sitl`` subprocess; ``port`` is where it listens once started."""

    def __init__(self, scenario: str | Path, log_path: str | Path, *, speedup: str = "max",
                 seed: int = 1, start_timeout_s: float = 60.0, extra_args: tuple[str, ...] = (),
                 preexec_fn=None):
        """``preexec_fn`` runs in the child before the sitl starts (e.g. to die with its parent)."""
        self.cmd = [sys.executable, "-m", "sitl.cli", str(scenario), "--listen", "udpin:127.0.0.1:0",
                    "--speedup", str(speedup), "--seed", str(seed), *extra_args]
        self.log_path = Path(log_path)
        self.start_timeout_s = start_timeout_s
        self.preexec_fn = preexec_fn
        self.proc: subprocess.Popen | None = None
        self.port: int | None = None
        self._port_found = threading.Event()
        self._reader: threading.Thread | None = None

    def start(self) -> int:
        """Launch and wait for the port (stopped again if it never comes)."""
        self.launch()
        return self.wait_port()

    def launch(self) -> None:
        """Start the process without waiting for it to listen (it imports and compiles meanwhile)."""
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "w", encoding="utf-8")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, text=True, bufsize=1,
                                     preexec_fn=self.preexec_fn)
        self._reader = threading.Thread(target=self._read, daemon=True, name="sitl-stdout")
        self._reader.start()

    def wait_port(self) -> int:
        """The port once the process reports it; stops it and raises SitlError if it never does."""
        try:
            return self._wait_port()
        except BaseException:
            self.stop()
            raise

    def _wait_port(self) -> int:
        assert self.proc is not None and self._reader is not None
        deadline = time.monotonic() + self.start_timeout_s
        while not self._port_found.wait(0.1):
            if self.proc.poll() is not None:
                self._reader.join(2.0)
                raise SitlError(f"sitl exited with code {self.proc.returncode} before listening "
                                f"(its output: {self.log_path}): {self._tail()}")
            if time.monotonic() > deadline:
                raise SitlError(f"sitl did not report its port within {self.start_timeout_s:g} s "
                                f"(its output: {self.log_path})")
        assert self.port is not None
        return self.port

    def _read(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            self._log.write(line)
            self._log.flush()
            if self.port is None:
                m = PORT_RE.search(line)
                if m:
                    self.port = int(m.group(1))
                    self._port_found.set()

    def _tail(self) -> str:
        try:
            lines = self.log_path.read_text(encoding="utf-8").strip().splitlines()
        except OSError:
            return ""
        return " | ".join(lines[-3:])

    def stop(self, timeout_s: float = 5.0) -> int | None:
        """Terminate (then kill) the process; returns its exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout_s)
        if self._reader is not None:
            self._reader.join(2.0)
        self._log.close()
        return self.proc.returncode

    def __enter__(self) -> SitlLauncher:
        self.start()
        return self

    def __exit__(self, *_exc) -> None:
        self.stop()


PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """In a child before exec: SIGTERM when the parent goes (Linux; elsewhere nothing)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def detach_from_ctrl_c() -> None:
    """In a child before exec: its own process group (a terminal's Ctrl-C goes to the ground
    station alone, which brings the vehicle home first) and SIGTERM when the parent goes."""
    os.setpgrp()
    die_with_parent()
