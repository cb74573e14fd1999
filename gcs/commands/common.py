"""What every command shares: its error type and exit codes, progress lines, the output folder."""

from __future__ import annotations

import sys
from pathlib import Path

EXIT_FAILED, EXIT_INPUT, EXIT_VEHICLE, EXIT_INTERRUPTED = 1, 2, 3, 130


class CliError(Exception):
    """One ``gcs CMD: error: ...`` line and the exit code."""

    def __init__(self, message: str, code: int = EXIT_INPUT):
        super().__init__(message)
        self.code = code


def info(text: str) -> None:
    """Progress messages: stderr, so stdout stays the table / JSON."""
    print(text, file=sys.stderr, flush=True)


def make_out_dir(out: Path) -> Path:
    """Create the output folder; a folder that cannot be made is named in a CliError."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CliError(f"--out {out}: could not create the output folder: {e.strerror or e}") from None
    return out
