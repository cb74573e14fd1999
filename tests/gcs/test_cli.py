"""The gcs command: plan output, energy refusal, upload, and every bad input's message + exit code."""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs.cli import EXIT_FAILED, EXIT_INPUT, EXIT_VEHICLE, build_parser, main
from protocol.wpl import read_wpl, write_wpl

from .conftest import FIVE_BALCONIES, MANHATTAN, ROOT, running_sitl

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run_main(capsys, *argv) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as e:  # argparse usage errors
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def two_target_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    code = main(["plan", str(MANHATTAN), "--targets", "2", "--out", str(out), "--json"])
    assert code == 0
    return out


@pytest.mark.timeout(60)
def test_plan_writes_a_mission_file_and_a_png(two_target_plan):
    items = read_wpl(two_target_plan / "mission.waypoints")
    assert items[0].current == 1 and items[-1].command == 21  # NAV_LAND
    png = (two_target_plan / "map.png").read_bytes()
    assert png.startswith(PNG_SIGNATURE)


@pytest.mark.timeout(60)
def test_plan_json_has_every_leg(capsys, tmp_path):
    code, out, _ = run_main(capsys, "plan", str(MANHATTAN), "--targets", "1", "--out", str(tmp_path),
                            "--json")
    assert code == 0
    data = json.loads(out)
    assert [leg["leg"] for leg in data["legs"]] == ["S->G1", "G1->S"]
    for leg in data["legs"]:
        assert leg["length_m"] > 0 and leg["predicted_energy_wh"] > 0 and leg["planning_time_s"] >= 0
        # The planned path keeps the vehicle radius plus the safety margin (5.3 m in Manhattan).
        assert leg["min_clearance_m"] >= 0.3 + 5.0 - 1e-6
    assert data["refused"] is None


@pytest.mark.timeout(60)
def test_plan_refuses_a_mission_over_the_battery(capsys, tmp_path):
    small = tmp_path / "small.toml"
    small.write_text(MANHATTAN.read_text().replace("capacity_mah = 2100.0", "capacity_mah = 450.0"))
    code, out, err = run_main(capsys, "plan", str(small), "--targets", "1", "--out", str(tmp_path / "o"))
    assert code == EXIT_FAILED
    assert "mission refused: target G1: no sortie can reach it with the reserve" in err
    assert "the usable pack is 4.0 Wh" in err and not (tmp_path / "o" / "mission.waypoints").exists()


@pytest.mark.slow
@pytest.mark.timeout(120)  # includes the session's sitl and plan fixtures when this test is the first to ask
def test_upload_command_verifies_against_a_vehicle(capsys, five_plan, sitl_port):
    mission = five_plan / "mission.waypoints"
    code, out, err = run_main(capsys, "upload", str(mission), "--connect", f"udpout:127.0.0.1:{sitl_port}")
    assert code == 0, err
    n = len(read_wpl(mission))
    assert out.strip() == f"uploaded {n} items to udpout:127.0.0.1:{sitl_port} and verified them by download"
    # stderr is not a terminal here: plain progress lines, no carriage returns
    assert "\r" not in err
    assert f"uploading {n}/{n}\n" in err and "uploading 1/" in err


def _quiet_port() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return s


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_vehicle_that_does_not_answer(capsys, two_target_plan):
    s = _quiet_port()
    try:
        t0 = time.monotonic()
        code, _, err = run_main(capsys, "upload", str(two_target_plan / "mission.waypoints"),
                                "--connect", f"udpout:127.0.0.1:{s.getsockname()[1]}", "--timeout", "1")
        assert time.monotonic() - t0 < 5
    finally:
        s.close()
    assert code == EXIT_VEHICLE and "no vehicle HEARTBEAT" in err


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
@pytest.mark.slow
def test_rejected_upload_names_the_mission_ack(capsys, five_plan, sitl_port, tmp_path):
    import dataclasses

    items = read_wpl(five_plan / "mission.waypoints")
    k = next(i for i, it in enumerate(items) if it.command == 211)  # DO_GRIPPER
    items[k] = dataclasses.replace(items[k], command=183)  # DO_SET_SERVO: not supported by the vehicle
    write_wpl(tmp_path / "servo.waypoints", items)
    code, _, err = run_main(capsys, "upload", str(tmp_path / "servo.waypoints"),
                            "--connect", f"udpout:127.0.0.1:{sitl_port}")
    assert code == EXIT_VEHICLE
    assert ("gcs upload: error: mission upload failed: vehicle rejected mission: "
            "MAV_MISSION_UNSUPPORTED") in err


BAD_INPUTS = [
    (("plan", "nope.toml"), EXIT_INPUT, "nope.toml: no such file"),
    (("plan", str(MANHATTAN), "--seed", "x"), 2, "argument --seed: 'x' is not an integer"),
    (("plan", str(MANHATTAN), "--targets", "0"), 2, "'0' must be at least 1"),
    (("plan", str(MANHATTAN), "--targets", "9"), EXIT_INPUT, "--targets 9: the scenario has only 5"),
    (("plan", str(MANHATTAN), "--scale", "-3"), 2, "'-3' must be a positive number"),
    (("plan", str(MANHATTAN), "--city-csv", "missing.csv"), EXIT_INPUT, "missing.csv: no such file"),
    (("upload", "missing.waypoints", "--connect", "udpout:127.0.0.1:14550"), EXIT_INPUT,
     "missing.waypoints: no such mission file"),
    (("upload", "x.waypoints", "--connect", "udpout:127.0.0.1:99999"), 2, "port 99999 outside 1..65535"),
    (("upload", "x.waypoints", "--connect", "udpout:no.such.host.invalid:14550"), 2, "unknown host"),
    (("upload", "x.waypoints", "--connect", "serial"), 2, "expected udpout:HOST:PORT"),
    (("fly", str(MANHATTAN), "--connect", "udpout:127.0.0.1:14550", "--timeout", "nan"), 2,
     "must be a positive number"),
    (("demo", "--speedup", "fast"), 2, "'fast' is not a number"),
    (("replay", "missing.tlog"), EXIT_INPUT, "missing.tlog: no such tlog file"),
    (("replay", "x.tlog", "--stream", "udpout:127.0.0.1:0"), 2, "port 0 outside 1..65535"),
]


@pytest.mark.timeout(60)
@pytest.mark.parametrize("argv, code, message", BAD_INPUTS, ids=[" ".join(a[:2]) + f" {i}" for i, (a, _, _)
                                                                 in enumerate(BAD_INPUTS)])
def test_bad_input_gives_its_message_and_exit_code(capsys, argv, code, message):
    got, out, err = run_main(capsys, *argv)
    assert got == code
    assert message in err
    assert "Traceback" not in err


@pytest.mark.timeout(60)
def test_bad_files_are_named(capsys, tmp_path):
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("name = \n")
    code, _, err = run_main(capsys, "plan", str(bad_toml))
    assert code == EXIT_INPUT and "bad.toml: not valid TOML" in err
    bad_wpl = tmp_path / "bad.waypoints"
    bad_wpl.write_text("QGC WPL 110\n0\t1\t3\t16\tx\n")
    code, _, err = run_main(capsys, "upload", str(bad_wpl), "--connect", "udpout:127.0.0.1:14550")
    assert code == EXIT_INPUT and "bad.waypoints" in err
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(b"\x00" * 7)
    code, _, err = run_main(capsys, "replay", str(junk))
    assert code == EXIT_INPUT and "no MAVLink messages" in err


@pytest.mark.timeout(60)
def test_the_installed_command_prints_no_traceback(tmp_path):
    gcs = Path(sys.executable).parent / "gcs"
    cmd = [str(gcs)] if gcs.exists() else [sys.executable, "-m", "gcs.cli"]
    r = subprocess.run([*cmd, "plan", str(tmp_path / "none.toml")], capture_output=True, text=True,
                       timeout=60, cwd=ROOT)
    assert r.returncode == EXIT_INPUT
    assert r.stderr.strip() == f"gcs plan: error: {tmp_path / 'none.toml'}: no such file"


# --------------------------------------------------------------------------
# MAVLink 2 signing against a real signing vehicle


@pytest.fixture(scope="module")
def signing_sitl(tmp_path_factory):
    d = tmp_path_factory.mktemp("signing")
    key = d / "vehicle.key"
    key.write_text("delivery drone passphrase\n")
    with running_sitl(d / "sitl.log", "--signing-key", str(key)) as sitl:
        yield sitl.port, key


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_upload_to_a_signing_vehicle_needs_its_key(capsys, five_plan, signing_sitl, monkeypatch):
    port, key = signing_sitl
    mission = str(five_plan / "mission.waypoints")
    addr = f"udpout:127.0.0.1:{port}"
    code, out, err = run_main(capsys, "upload", mission, "--connect", addr, "--signing-key", str(key))
    assert code == 0, err
    assert "verified them by download" in out and "(MAVLink 2 signing)" in err
    # the same passphrase from the environment: GCS_SIGNING_KEY (env) or any variable (env:VAR)
    monkeypatch.setenv("GCS_SIGNING_KEY", "delivery drone passphrase")
    monkeypatch.setenv("MY_KEY", "delivery drone passphrase")
    for spec in ("env", "env:MY_KEY"):
        code, out, err = run_main(capsys, "upload", mission, "--connect", addr, "--signing-key", spec)
        assert code == 0, (spec, err)
    # without the key: the vehicle drops every unsigned command; a clear error after a bounded wait
    t0 = time.monotonic()
    code, out, err = run_main(capsys, "upload", mission, "--connect", addr)
    assert time.monotonic() - t0 < 8.0
    assert code == EXIT_VEHICLE and out == ""
    assert "warning: the vehicle signs its messages" in err
    assert "gcs upload: error: mission upload failed: no answer from vehicle" in err
    assert "the vehicle signs its messages (MAVLink 2 signing) and drops unsigned commands: " \
           "give --signing-key" in err
    # another key: the vehicle's packets fail our signature check, and we say so
    other = key.parent / "other.key"
    other.write_text("not the vehicle's passphrase")
    t0 = time.monotonic()
    code, _, err = run_main(capsys, "upload", mission, "--connect", addr, "--signing-key", str(other))
    assert time.monotonic() - t0 < 8.0
    assert code == EXIT_VEHICLE
    assert "packets from the vehicle failed the signature check (signed with another key): " \
           "check --signing-key" in err


@pytest.mark.slow
@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_signing_to_a_vehicle_that_does_not_sign_is_named(capsys, five_plan, sitl_port, tmp_path):
    key = tmp_path / "k"
    key.write_text("some passphrase")
    t0 = time.monotonic()
    code, _, err = run_main(capsys, "upload", str(five_plan / "mission.waypoints"),
                            "--connect", f"udpout:127.0.0.1:{sitl_port}", "--signing-key", str(key))
    assert time.monotonic() - t0 < 8.0
    assert code == EXIT_VEHICLE
    assert "failed the signature check (not signed): check --signing-key" in err


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_bad_signing_key_is_named(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("GCS_SIGNING_KEY", raising=False)
    argv = ("upload", str(tmp_path / "m.waypoints"), "--connect", "udpout:127.0.0.1:14550")
    (tmp_path / "m.waypoints").write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t40.7\t-73.9\t0\t1\n")
    code, _, err = run_main(capsys, *argv, "--signing-key", "env")
    assert code == EXIT_INPUT
    assert "--signing-key env: signing key: environment variable GCS_SIGNING_KEY is not set or empty" in err
    code, _, err = run_main(capsys, *argv, "--signing-key", str(tmp_path / "none.key"))
    assert code == EXIT_INPUT and f"signing key file {tmp_path / 'none.key'}: No such file" in err
    code, _, err = run_main(capsys, "demo", "--signing-key", "env:NO_SUCH_VARIABLE_HERE")
    assert code == EXIT_INPUT and "environment variable NO_SUCH_VARIABLE_HERE is not set" in err


# --------------------------------------------------------------------------
# CLI polish: messages a person can act on


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_plan_names_an_output_folder_it_cannot_create(capsys):
    code, out, err = run_main(capsys, "plan", str(FIVE_BALCONIES), "--out", "/proc/nope")
    assert code == EXIT_INPUT and out == ""
    assert err.strip() == ("gcs plan: error: --out /proc/nope: could not create the output folder: "
                           "No such file or directory")


@pytest.mark.timeout(90)  # includes the session fixtures (a sitl, a plan) when first to ask
def test_a_box_csv_given_as_scenario_suggests_city_csv(capsys, tmp_path):
    csv = tmp_path / "paper_boxes.csv"
    csv.write_text("-12.02499,-1.175,0.05,4,2.2,6\n-6.22499,-11.375,0.02499,3.7,1.8,6.8\n")
    code, _, err = run_main(capsys, "plan", str(csv))
    assert code == EXIT_INPUT
    assert f"{csv}: a box CSV" in err and "not a scenario TOML" in err
    assert f"--city-csv {csv} --scale 100" in err and "not valid TOML" not in err
    # the same content under another name is recognised too; a plain bad TOML is still "not valid TOML"
    txt = tmp_path / "boxes.txt"
    txt.write_text(csv.read_text())
    code, _, err = run_main(capsys, "plan", str(txt))
    assert code == EXIT_INPUT and f"--city-csv {txt} --scale 100" in err


def test_every_flag_has_help_text():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    missing = []
    for name, sp in sub.choices.items():
        for action in sp._actions:
            if isinstance(action, argparse._SubParsersAction):
                continue
            if not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert not missing, f"no help text: {missing}"
    fly_help = sub.choices["fly"].format_help()
    assert "--connect ADDR" in fly_help and "udpout:HOST:PORT" in fly_help


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_network_error_mid_flight_is_a_vehicle_error(capsys, tmp_path, monkeypatch):
    """A socket error once the vehicle is armed is the link failing (exit 3), not bad input (exit 2)."""
    import errno

    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from gcs.flight.fly import MODE_AUTO
    from protocol.link import MavLink

    real_send = MavLink.send

    def send(self, msg):
        if (msg.get_type() == "COMMAND_LONG" and msg.command == mavlink.MAV_CMD_DO_SET_MODE
                and msg.param2 == MODE_AUTO):
            raise OSError(errno.ENETUNREACH, "Network is unreachable")
        real_send(self, msg)

    with running_sitl(tmp_path / "sitl.log", speedup="5") as sitl:
        monkeypatch.setattr(MavLink, "send", send)
        code, _, err = run_main(capsys, "fly", str(FIVE_BALCONIES), "--targets", "1", "--candidates", "1",
                                "--connect", f"udpout:127.0.0.1:{sitl.port}", "--out", str(tmp_path))
    assert "armed" in err
    assert code == EXIT_VEHICLE, err[-1500:]
    assert f"link udpout:127.0.0.1:{sitl.port} failed: Network is unreachable" in err
    assert "the vehicle was disarmed on the pad" in err  # never left armed when AUTO fails


@pytest.mark.timeout(60)
def test_a_balcony_whose_first_routes_miss_the_pack_is_planned_again_with_fresh_seeds(capsys, tmp_path):
    """Seed 30's route to G5 alone needs 19.5 Wh of the 18.6 Wh usable; the planner's later
    rounds (seeds 31..34) find one that fits, so the delivery is planned, not refused."""
    text = MANHATTAN.read_text()
    only_g5 = tmp_path / "g5.toml"
    only_g5.write_text(text[:text.index("[[targets]]")] + "[[targets]]\n" + text[text.index('name = "G5"'):])
    code, out, err = run_main(capsys, "plan", str(only_g5), "--seed", "30", "--candidates", "1",
                              "--out", str(tmp_path / "o"), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert "G5 alone: 4 more planning round(s)" in err
    assert data["sorties"][0]["seed"] == 34
    assert data["sorties"][0]["total_energy_wh"] <= data["usable_energy_wh"]
