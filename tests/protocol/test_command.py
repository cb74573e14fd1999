"""Command protocol: CommandSender (pure, real encoding) and send_command over UDP."""

from __future__ import annotations

import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from protocol.command import (
    CommandParams,
    CommandSender,
    CommandTimeoutError,
    command_ack,
    command_int_msg,
    command_long_msg,
    send_command,
)
from protocol.link import MavLink
from tests.protocol.sim import GCS_IDS, VEHICLE_IDS, Wire

pytestmark = pytest.mark.timeout(30)

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
P = CommandParams(timeout_s=0.5, max_retries=3, in_progress_timeout_s=2.0)


def ack(command=ARM, result=mavlink.MAV_RESULT_ACCEPTED, progress=0, to=GCS_IDS, src=VEHICLE_IDS):
    return Wire(src).carry(mavlink.MAVLink_command_ack_message(command, result, progress, 0, *to))


def run_lossy(op: CommandSender, answer, dt_s=0.05, max_s=20.0):
    """Drive ``op``; ``answer(cmd_msg)`` returns the ACKs the vehicle sends back."""
    wire = Wire(GCS_IDS)
    sent = [wire.carry(m) for m in op.start(0.0)]
    t = 0.0
    while not op.done and t < max_s:
        t += dt_s
        replies = [r for m in sent for r in answer(m)]
        sent = []
        for r in replies:
            op.handle(Wire(VEHICLE_IDS).carry(r), t)
        sent = [wire.carry(m) for m in op.poll(t)]
    return t


def test_accepted_on_first_try():
    op = CommandSender(command_long_msg(1, 1, ARM, 1), P)
    run_lossy(op, lambda m: [command_ack(m, mavlink.MAV_RESULT_ACCEPTED)])
    assert op.done and op.ok and op.tries == 1


def test_lost_acks_are_retried_with_the_confirmation_counter():
    confirmations = []

    def answer(m):
        confirmations.append(m.confirmation)
        return [command_ack(m, mavlink.MAV_RESULT_ACCEPTED)] if m.confirmation == 2 else []

    op = CommandSender(command_long_msg(1, 1, ARM, 1), P)
    run_lossy(op, answer)
    assert op.ok and confirmations == [0, 1, 2]


def test_no_ack_gives_up_after_bounded_retries():
    op = CommandSender(command_long_msg(1, 1, ARM, 1), P)
    t = run_lossy(op, lambda m: [])
    assert op.done and op.result is None and not op.ok
    assert op.error == "no COMMAND_ACK for MAV_CMD_COMPONENT_ARM_DISARM after 4 tries"
    assert t <= 4 * P.timeout_s + 0.2


def test_a_refusal_is_a_result_value():
    op = CommandSender(command_long_msg(1, 1, ARM, 1), P)
    run_lossy(op, lambda m: [command_ack(m, mavlink.MAV_RESULT_DENIED)])
    assert op.done and op.result == mavlink.MAV_RESULT_DENIED and op.error is None and op.tries == 1


def test_in_progress_stops_resending_and_waits_for_the_final_ack():
    op = CommandSender(command_long_msg(1, 1, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION), P)
    op.start(0.0)
    op.handle(ack(mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, mavlink.MAV_RESULT_IN_PROGRESS, 40), 0.1)
    assert op.in_progress and op.progress == 40
    assert op.poll(1.5) == []  # past timeout_s, but it is working on it
    op.handle(ack(mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, mavlink.MAV_RESULT_ACCEPTED), 1.8)
    assert op.ok


def test_in_progress_without_a_final_ack_times_out():
    op = CommandSender(command_long_msg(1, 1, ARM), P)
    op.start(0.0)
    op.handle(ack(result=mavlink.MAV_RESULT_IN_PROGRESS), 0.1)
    op.poll(2.2)
    assert op.done and op.result is None and "IN_PROGRESS" in op.error


def test_acks_for_other_commands_or_other_gcs_are_ignored():
    op = CommandSender(command_long_msg(1, 1, ARM, 1), P)
    op.start(0.0)
    op.handle(ack(command=mavlink.MAV_CMD_DO_SET_MODE), 0.1)
    op.handle(ack(to=(245, 190)), 0.1)
    op.handle(ack(src=(2, 1)), 0.1)
    assert not op.done
    op.handle(ack(), 0.2)
    assert op.ok


def test_command_int_is_resent_unchanged():
    msg = command_int_msg(1, 1, mavlink.MAV_CMD_DO_REPOSITION, -1, 0, 0, 0, 407580000, -739855000, 30)
    op = CommandSender(msg, P)
    seen = []
    run_lossy(op, lambda m: seen.append((m.get_type(), m.x, m.y, m.z)) or [])
    assert len(seen) == 4 and len(set(seen)) == 1 and seen[0] == ("COMMAND_INT", 407580000, -739855000, 30.0)


def test_command_ack_is_addressed_to_the_asker():
    asked = Wire((245, 190)).carry(command_long_msg(1, 1, ARM, 1))
    reply = command_ack(asked, mavlink.MAV_RESULT_UNSUPPORTED)
    assert (reply.command, reply.result, reply.target_system, reply.target_component) == (
        ARM, mavlink.MAV_RESULT_UNSUPPORTED, 245, 190)


def test_too_many_params_is_an_error():
    with pytest.raises(ValueError, match="8 params"):
        command_long_msg(1, 1, ARM, *range(8))


class AckingVehicle:
    """Answers COMMAND_LONG/INT over UDP; ignores the first ``drop`` tries."""

    def __init__(self, drop: int = 0, result=mavlink.MAV_RESULT_ACCEPTED) -> None:
        self.link = MavLink.listen("127.0.0.1", 0, source_system=1, source_component=1)
        self.drop, self.result, self.seen = drop, result, []
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            m = self.link.recv(0.02)
            if m is None or m.get_type() not in ("COMMAND_LONG", "COMMAND_INT"):
                continue
            self.seen.append(m)
            if len(self.seen) > self.drop:
                self.link.send(command_ack(m, self.result))

    def close(self) -> None:
        self._stop.set()
        self._t.join()
        self.link.close()


@pytest.mark.parametrize("use_int", [False, True])
def test_send_command_over_udp_retries_and_returns_the_result(use_int):
    vehicle = AckingVehicle(drop=2, result=mavlink.MAV_RESULT_TEMPORARILY_REJECTED)
    try:
        with MavLink.connect("127.0.0.1", vehicle.link.local_port) as gcs:
            notes = []
            result = send_command(gcs, 1, 1, ARM, 1, timeout_s=0.15, retries=3, use_int=use_int,
                                  notify=notes.append)
        assert result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        assert notes == [f"no COMMAND_ACK for MAV_CMD_COMPONENT_ARM_DISARM after 0.15 s, sending it again "
                         f"({k}/4)" for k in (2, 3)]
        if not use_int:
            assert [m.confirmation for m in vehicle.seen] == [0, 1, 2]
    finally:
        vehicle.close()


def test_send_command_raises_when_nobody_answers():
    vehicle = AckingVehicle(drop=100)
    try:
        with MavLink.connect("127.0.0.1", vehicle.link.local_port) as gcs:
            t0 = time.monotonic()
            with pytest.raises(CommandTimeoutError, match="after 3 tries"):
                send_command(gcs, 1, 1, ARM, 1, timeout_s=0.1, retries=2)
            assert time.monotonic() - t0 < 1.5
    finally:
        vehicle.close()
