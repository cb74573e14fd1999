"""Ctrl-C for the commands that fly (``gcs fly``, ``gcs demo``): home first, then out.

Python turns SIGINT into ``KeyboardInterrupt`` only when the process started with
SIGINT at its default; a process started with SIGINT ignored (a background job of a
shell without job control, as ``make test &`` or a CI runner starts it, and every
child it starts) never hears Ctrl-C at all, and a ``KeyboardInterrupt`` raised while
a finaliser runs is printed and dropped. So these commands do not rely on it: they
install their own handler (whatever the process inherited), which sets a
``threading.Event`` the flight library looks at between every step and on every
monitor pass (``gcs.flight.delivery.fly_delivery(stop=...)``):

* first Ctrl-C: a vehicle in the air is sent home (RTL) and the command waits for
  the landing; one that has not taken off stays (or is put back) disarmed and the
  command ends; while nothing is connected yet (planning) it also raises
  ``KeyboardInterrupt`` so the planner stops at once;
* second Ctrl-C: leave at once (exit 130), whatever is flying (a sitl started by
  ``gcs demo`` dies with its parent).

The handler writes with ``os.write``: a signal handler that prints could interrupt a
``print`` in progress and fail on the re-entered stream.
"""

from __future__ import annotations

import os
import signal
import threading

from gcs.commands.common import EXIT_INTERRUPTED


class CtrlC:
    """The SIGINT handler of one flying command, installed for the ``with`` block."""

    def __init__(self) -> None:
        self.stop = threading.Event()
        """Set by the first Ctrl-C; hand it to the flight library."""
        self.flying = False
        """True once a vehicle may be armed: from then on Ctrl-C only sets ``stop``."""
        self._old = None

    def __enter__(self) -> CtrlC:
        self._old = signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def __exit__(self, *_exc) -> None:
        signal.signal(signal.SIGINT, self._old)

    def _on_sigint(self, _signum, _frame) -> None:
        if self.stop.is_set():
            os.write(2, b"\nsecond Ctrl-C: leaving at once\n")
            os._exit(EXIT_INTERRUPTED)
        self.stop.set()
        if not self.flying:
            raise KeyboardInterrupt
        os.write(2, b"\nCtrl-C: a flying vehicle is sent home (RTL), one on the ground stays disarmed;"
                    b" Ctrl-C again leaves at once\n")
