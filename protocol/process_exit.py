"""Leave a command-line process without the interpreter's teardown.

Tearing down numba's compiled code, LLVM and the numpy/scipy modules takes about
0.2 s of wall time per process after its work is done; `gcs demo` waits for its
sitl to exit and a campaign starts two such processes per flight. Both commands
close their files and sockets before they return, so after flushing the standard
streams nothing is lost by skipping the teardown (``os._exit``). Only the
process entry points call this; ``main()`` stays callable from tests.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import NoReturn


def run_and_exit(main: Callable[[], int | None]) -> NoReturn:
    """Run ``main`` and exit with its code without the teardown; an exception exits as usual."""
    code = main()
    code = 0 if code is None else int(code)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: what was written is all there is
            pass
    os._exit(code)
