"""The wind flags, once, for both processes: ``--wind-speed --wind-from --turbulence`` (and, on
the simulator, ``--turbulence-length --wind-seed``).

``sitl`` flies in the air they give; ``gcs plan|fly|demo`` plans for it as the forecast;
``gcs demo`` and campaign flights start a sitl in the air they planned for, through
:func:`wind_flags` (the one bridge from a :class:`~protocol.scenario.Wind` back to flags).
Each flag given replaces one field of the scenario's ``[wind]``; a flag not given keeps it.
"""

from __future__ import annotations

import dataclasses

from protocol.arg_types import finite_float, nonneg_float, positive_float, seed_int
from protocol.scenario import Wind

FLAG_FIELDS = (("--wind-speed", "speed_mps"), ("--wind-from", "from_deg"), ("--turbulence", "turbulence_mps"),
               ("--turbulence-length", "turbulence_length_m"), ("--wind-seed", "seed"))
"""Each flag and the :class:`Wind` field it sets."""


def add_wind_args(parser, what: str, *, gust_field: bool = False) -> None:
    """Add the wind flags to ``parser`` (a parser or an argument group); ``what`` says what the
    wind is for (shown in the help); ``gust_field`` adds the gust length and the turbulence seed."""
    parser.add_argument("--wind-speed", type=nonneg_float, metavar="MPS",
                        help=f"steady wind speed, m/s ({what}; default the scenario's [wind])")
    parser.add_argument("--wind-from", type=finite_float, metavar="DEG",
                        help="direction the wind blows from, degrees clockwise from north")
    parser.add_argument("--turbulence", type=nonneg_float, metavar="MPS",
                        help="turbulence: rms gust per horizontal axis, m/s (0.7 of it vertically)")
    if gust_field:
        parser.add_argument("--turbulence-length", type=positive_float, metavar="M",
                            help="gust correlation length, m")
        parser.add_argument("--wind-seed", type=seed_int, metavar="N", help="turbulence seed (integer >= 0)")


def wind_changes(args) -> dict:
    """The :class:`Wind` fields the parsed flags set (those given)."""
    return {name: v for flag, name in FLAG_FIELDS
            if (v := getattr(args, flag[2:].replace("-", "_"), None)) is not None}


def apply_wind_changes(wind: Wind, changes: dict) -> Wind:
    """``wind`` with ``changes``; a value the wind refuses is a ValueError naming its flag."""
    try:
        return dataclasses.replace(wind, **changes)
    except ValueError as e:
        text = str(e)
        for flag, name in FLAG_FIELDS:
            text = text.replace(f"wind.{name}", flag)
        raise ValueError(text) from None


def wind_flags(speed_mps: float, from_deg: float, turbulence_mps: float | None = None) -> list[str]:
    """The flags that make a ``sitl`` fly in this steady wind (and turbulence, when given)."""
    flags = ["--wind-speed", f"{speed_mps:g}", "--wind-from", f"{from_deg:g}"]
    return flags + (["--turbulence", f"{turbulence_mps:g}"] if turbulence_mps is not None else [])
