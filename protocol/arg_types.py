"""The argparse number types both command lines use (``gcs`` and ``sitl``): one of each.

Also the ``--signing-key`` metavar (here, not in :mod:`protocol.link`, so that building a
parser does not import pymavlink). Each type raises ``argparse.ArgumentTypeError`` naming
the text and what it must be (argparse turns it into a usage error, exit 2).
"""

from __future__ import annotations

import argparse
import math

SIGNING_KEY_SPEC = "FILE|env|env:VAR"
"""The metavar of a ``--signing-key`` option that :func:`protocol.link.signing_key_from_spec` reads."""


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def positive_float(text: str) -> float:
    v = _number(text)
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return v


def nonneg_float(text: str) -> float:
    v = _number(text)
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a number >= 0")
    return v


def finite_float(text: str) -> float:
    v = _number(text)
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return v


def probability(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = -1.0
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: a probability 0..1 (0.3 = 30 %)")
    return v


def _int_at_least(minimum: int, what: str):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be {what}")
        return v

    return parse


positive_int = _int_at_least(1, "at least 1")
seed_int = _int_at_least(0, "0 or more")
