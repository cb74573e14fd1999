"""Read-back verification: an exact copy, ArduCopter's legitimate rewrites, and real differences."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from gcs.mission.readback import compare_readback
from protocol.wpl import read_wpl

M = mavlink


@pytest.fixture(scope="module")
def sent(five_plan):
    return read_wpl(five_plan / "mission.waypoints")


def as_arducopter_stores(items):
    """The read-back a real ArduCopter gives (written from AP_Mission.cpp by hand, for the test)."""
    out = []
    for it in items:
        if it.seq == 0:
            out.append(dataclasses.replace(it, frame=M.MAV_FRAME_GLOBAL, z=12.34, x=it.x + 3, y=it.y - 2,
                                           current=0))
            continue
        r = dataclasses.replace(it, param2=0.0, param3=0.0, param4=0.0, current=0)
        if it.command == M.MAV_CMD_NAV_WAYPOINT:
            r = dataclasses.replace(r, param1=float(int(it.param1)))
        if it.command == M.MAV_CMD_NAV_LAND:
            r = dataclasses.replace(r, param4=1.0)
        if it.command == M.MAV_CMD_DO_GRIPPER:
            r = dataclasses.replace(r, frame=0, param2=it.param2)
        else:
            z = float(np.float32(int(np.float32(it.z) * np.float32(100)) / np.float32(100)))
            r = dataclasses.replace(r, z=z)
        out.append(r)
    return out


def test_an_exact_copy_is_verified_without_notes(sent):
    result = compare_readback(sent, list(sent))
    assert result.ok and result.notes == []


def test_what_arducopter_changes_is_accepted_and_listed(sent):
    back = as_arducopter_stores(sent)
    assert back != sent
    result = compare_readback(sent, back)
    assert result.ok, result.differences
    text = "\n".join(result.notes)
    assert "item 0 read back as the vehicle's home" in text
    assert "NAV_WAYPOINT acceptance radius not kept by ArduCopter" in text
    assert "NAV_LAND yaw rewritten to +-1" in text


@pytest.mark.parametrize("change, named", [
    (lambda it: dataclasses.replace(it, x=it.x + 10), "position sent"),
    (lambda it: dataclasses.replace(it, z=it.z + 0.5), "altitude sent"),
    (lambda it: dataclasses.replace(it, param1=it.param1 + 1.0), "hold time sent"),
    (lambda it: dataclasses.replace(it, command=M.MAV_CMD_NAV_LOITER_UNLIM), "read back as item"),
])
def test_a_real_difference_is_named_even_among_arducopter_rewrites(sent, change, named):
    k = next(i for i, it in enumerate(sent) if it.command == M.MAV_CMD_NAV_WAYPOINT and it.param1 > 0)
    back = as_arducopter_stores(sent)
    back[k] = change(back[k])
    result = compare_readback(sent, back)
    assert not result.ok
    assert any(f"item {k} (NAV_WAYPOINT)" in d and named in d for d in result.differences), result.differences


def test_a_missing_item_is_named(sent):
    result = compare_readback(sent, list(sent)[:-1])
    assert result.differences == [f"{len(sent)} items sent, {len(sent) - 1} read back"]
