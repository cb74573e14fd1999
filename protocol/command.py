"""MAVLink command protocol: COMMAND_LONG / COMMAND_INT answered by COMMAND_ACK.

GCS side, a pure state machine (no sockets, no clocks)::

    op = CommandSender(command_long_msg(1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 1), CommandParams())
    out = op.start(now_s); out = op.handle(msg, now_s); out = op.poll(now_s)
    op.done, op.result (MAV_RESULT or None), op.ok, op.error, op.in_progress, op.progress

On ``timeout_s`` without an ACK the command is re-sent, COMMAND_LONG with
``confirmation`` incremented (the spec's way to tell a retry from a new
command; COMMAND_INT has no such field and is re-sent as is), at most
``max_retries`` times.  ``MAV_RESULT_IN_PROGRESS`` stops the re-sending and
waits up to ``in_progress_timeout_s`` (restarted by each progress update) for
the final ACK.  Any other result ends the operation; it is a value
(``op.result``), not an exception.

Blocking wrapper over a ``protocol.link.MavLink`` (wall clock)::

    result = send_command(link, 1, 1, MAV_CMD_COMPONENT_ARM_DISARM, 1,
                          timeout_s=1.0, retries=3)          # -> MAV_RESULT int
    # raises CommandTimeoutError when no final COMMAND_ACK arrives

Vehicle side: ``command_ack(msg, result)`` builds the COMMAND_ACK for a
received COMMAND_LONG/COMMAND_INT, addressed to its sender.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = [
    "CommandParams",
    "CommandSender",
    "CommandTimeoutError",
    "command_ack",
    "command_int_msg",
    "command_long_msg",
    "mav_cmd_name",
    "mav_result_name",
    "send_command",
]


class CommandTimeoutError(RuntimeError):
    """No (final) COMMAND_ACK arrived for a command."""


def mav_result_name(result: int) -> str:
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_RESULT({result})"


def mav_cmd_name(command: int) -> str:
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"MAV_CMD({command})"


@dataclass(frozen=True)
class CommandParams:
    timeout_s: float = 1.0  # wait for an ACK before re-sending
    max_retries: int = 3  # re-sends before giving up
    in_progress_timeout_s: float = 10.0  # after IN_PROGRESS, wait this long for the final ACK
    own_system: int = 255  # our ids: ACKs addressed to others are ignored
    own_component: int = mavlink.MAV_COMP_ID_MISSIONPLANNER

    def __post_init__(self) -> None:
        if self.timeout_s <= 0 or self.max_retries < 0 or self.in_progress_timeout_s <= 0:
            raise ValueError(f"CommandParams: bad values {self}")


def command_long_msg(target_system: int, target_component: int, command: int,
                     *params: float, confirmation: int = 0) -> mavlink.MAVLink_command_long_message:
    """COMMAND_LONG with up to seven params (missing ones are 0)."""
    if len(params) > 7:
        raise ValueError(f"{mav_cmd_name(command)}: {len(params)} params, COMMAND_LONG has 7")
    p = [float(v) for v in params] + [0.0] * (7 - len(params))
    return mavlink.MAVLink_command_long_message(target_system, target_component, command, confirmation, *p)


def command_int_msg(target_system: int, target_component: int, command: int,
                    param1: float = 0.0, param2: float = 0.0, param3: float = 0.0,
                    param4: float = 0.0, x: int = 0, y: int = 0, z: float = 0.0, *,
                    frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
                    ) -> mavlink.MAVLink_command_int_message:
    """COMMAND_INT; ``x``/``y`` are latitude/longitude in 1e-7 degrees for global frames."""
    return mavlink.MAVLink_command_int_message(
        target_system, target_component, frame, command, 0, 0,
        float(param1), float(param2), float(param3), float(param4), int(x), int(y), float(z))


class CommandSender:
    """Sends one command and waits for its COMMAND_ACK, retrying on timeout."""

    def __init__(self, msg: Any, params: CommandParams | None = None) -> None:
        if msg.get_type() not in ("COMMAND_LONG", "COMMAND_INT"):
            raise ValueError(f"CommandSender needs COMMAND_LONG or COMMAND_INT, not {msg.get_type()}")
        self.msg = msg
        self.params = params or CommandParams()
        self.done = False
        self.result: int | None = None
        self.result_param2 = 0
        self.error: str | None = None
        self.in_progress = False
        self.progress = 0  # percent from IN_PROGRESS ACKs (255: unknown)
        self.tries = 0
        self._last_s = 0.0

    @property
    def ok(self) -> bool:
        return self.result == mavlink.MAV_RESULT_ACCEPTED

    @property
    def name(self) -> str:
        return mav_cmd_name(self.msg.command)

    def start(self, now_s: float) -> list[Any]:
        self.tries = 1
        self._last_s = now_s
        return [self.msg]

    def handle(self, msg: Any, now_s: float) -> list[Any]:
        if self.done or self.tries == 0 or msg.get_type() != "COMMAND_ACK":
            return []
        if msg.command != self.msg.command or msg.get_srcSystem() != self.msg.target_system:
            return []
        if self.msg.target_component not in (0, msg.get_srcComponent()):
            return []
        if getattr(msg, "target_system", 0) not in (0, self.params.own_system):
            return []
        if getattr(msg, "target_component", 0) not in (0, self.params.own_component):
            return []
        if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
            self.in_progress = True
            self.progress = msg.progress
            self._last_s = now_s
            return []
        self.done = True
        self.result = msg.result
        self.result_param2 = msg.result_param2
        return []

    def poll(self, now_s: float) -> list[Any]:
        if self.done or self.tries == 0:
            return []
        if self.in_progress:
            if now_s - self._last_s >= self.params.in_progress_timeout_s:
                self._give_up(f"no final COMMAND_ACK for {self.name} "
                              f"{self.params.in_progress_timeout_s:.1f} s after IN_PROGRESS")
            return []
        if now_s - self._last_s < self.params.timeout_s:
            return []
        if self.tries > self.params.max_retries:
            self._give_up(f"no COMMAND_ACK for {self.name} after {self.tries} tries")
            return []
        self.tries += 1
        self._last_s = now_s
        if self.msg.get_type() == "COMMAND_LONG":
            self.msg = command_long_msg(
                self.msg.target_system, self.msg.target_component, self.msg.command,
                self.msg.param1, self.msg.param2, self.msg.param3, self.msg.param4,
                self.msg.param5, self.msg.param6, self.msg.param7,
                confirmation=min(self.msg.confirmation + 1, 255))
        return [self.msg]

    def _give_up(self, error: str) -> None:
        self.done = True
        self.error = error


def send_command(link: Any, target_system: int, target_component: int, command: int,
                 *params: float, timeout_s: float = 1.0, retries: int = 3, use_int: bool = False,
                 frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                 in_progress_timeout_s: float = 10.0,
                 notify: Callable[[str], None] | None = None) -> int:
    """Send a command and return the vehicle's MAV_RESULT; raise CommandTimeoutError if none.

    With ``use_int`` it goes as COMMAND_INT: params 5 and 6 become the integer
    ``x``/``y`` (1e-7 degrees in global frames) and param 7 ``z``.  ``notify``
    hears each re-send ("no COMMAND_ACK for ... after 1.0 s, sending it again (2/4)").
    """
    if use_int:
        p = list(params) + [0.0] * (7 - len(params))
        msg = command_int_msg(target_system, target_component, command, p[0], p[1], p[2], p[3],
                              int(p[4]), int(p[5]), p[6], frame=frame)
    else:
        msg = command_long_msg(target_system, target_component, command, *params)
    op = CommandSender(msg, CommandParams(
        timeout_s=timeout_s, max_retries=retries, in_progress_timeout_s=in_progress_timeout_s,
        own_system=link.source_system, own_component=link.source_component))
    with link.subscribe() as sub:
        for m in op.start(time.monotonic()):
            link.send(m)
        while not op.done:
            msg_in = sub.recv(0.02)
            now = time.monotonic()
            out = op.handle(msg_in, now) if msg_in is not None else []
            tries = op.tries
            out += op.poll(now)
            if notify is not None and op.tries > tries:
                notify(f"no COMMAND_ACK for {op.name} after {timeout_s:g} s, sending it again "
                       f"({op.tries}/{retries + 1})")
            for m in out:
                link.send(m)
    if op.result is None:
        raise CommandTimeoutError(op.error or f"no COMMAND_ACK for {op.name}")
    return op.result


def command_ack(msg: Any, result: int, progress: int = 0,
                result_param2: int = 0) -> mavlink.MAVLink_command_ack_message:
    """The COMMAND_ACK answering ``msg`` (a received COMMAND_LONG/INT), addressed to its sender."""
    return mavlink.MAVLink_command_ack_message(
        msg.command, result, progress, result_param2, msg.get_srcSystem(), msg.get_srcComponent())
