"""The robot emulator's parts, each on its own: the serial line (a real pseudo-terminal), the
camera server (real HTTP), the fault injector, the physics loop (real PyBullet) and the
firmware's protocol. `test_robot.py` runs them together, as a process, against the driver."""

import json
import os
import time
import urllib.request

import cv2
import numpy as np
import pytest

from vasctk import phantoms
from vasctk.config.backends import EmulatorConfig, FaultConfig, MujocoWireParams, WireParams
from vasctk.config.schema import PhantomConfig
from vasctk.robot import protocol as P
from vasctk.robot.emulator.camera_server import CameraServer
from vasctk.robot.emulator.events import EventLog
from vasctk.robot.emulator.faults import FaultInjector
from vasctk.robot.emulator.firmware import FIRMWARE, Firmware
from vasctk.robot.emulator.link import PtyLink
from vasctk.robot.emulator.motors import Motors


def test_the_link_is_a_pseudo_terminal_carrying_lines_both_ways():
    link = PtyLink()
    host = os.open(link.port, os.O_RDWR | os.O_NOCTTY)
    try:
        os.write(host, b"1 PING*AAAA\n\n2 STOP*BBBB\n")
        got = []
        for line in link.lines(lambda: len(got) < 2):
            got.append(line)
        assert got == [b"1 PING*AAAA", b"2 STOP*BBBB"]  # the blank line skipped
        link.write(b"1 OK*CCCC\n")
        assert os.read(host, 64) == b"1 OK*CCCC\n"
    finally:
        os.close(host)
        link.close()
    link.write(b"nobody listens\n")  # a closed line swallows writes: the watchdog acts


def test_the_camera_server_streams_the_latest_frame_as_mjpeg():
    frame = np.zeros((60, 80, 3), np.uint8)
    frame[20:40, 30:50] = (0, 0, 255)
    server = CameraServer(lambda: frame, fps=50.0)
    server.start()
    try:
        deadline = time.monotonic() + 10
        while not server.jpeg and time.monotonic() < deadline:
            time.sleep(0.02)
        with urllib.request.urlopen(server.url, timeout=10) as stream:
            assert stream.headers["Content-Type"].startswith("multipart/x-mixed-replace")
            data = b""
            while data.count(b"--frame") < 2:
                data += stream.read(1024)
        part = data.split(b"--frame")[1]
        jpeg = part.split(b"\r\n\r\n", 1)[1]
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert image.shape == frame.shape
        assert image[30, 40, 2] > 200 and image[5, 5].max() < 30  # red square on black
    finally:
        server.close()


def _faults(tmp_path, **cfg) -> tuple[FaultInjector, list[dict]]:
    event = EventLog(tmp_path / "events.jsonl")
    injector = FaultInjector(FaultConfig(**cfg), np.random.default_rng(0), event)

    def events() -> list[dict]:
        path = tmp_path / "events.jsonl"
        return [json.loads(x) for x in path.read_text().splitlines()] if path.exists() else []

    return injector, events


def test_the_fault_injector_strikes_as_configured(tmp_path):
    reply = P.encode(7, P.OK)
    clean, _ = _faults(tmp_path / "a")
    assert clean.outgoing(reply) == (reply, 0.0) and clean.current(moving=True) is None
    assert not clean.loses_reply_to(P.STOP) and not clean.disconnects(10**6)

    (tmp_path / "b").mkdir()
    muted, events = _faults(tmp_path / "b", mute_after_moves=2)
    muted.motion_command()
    assert muted.outgoing(reply)[0] == reply
    muted.motion_command()  # the second move's reply still leaves, none after it
    assert muted.outgoing(reply)[0] == reply and muted.outgoing(reply)[0] is None
    assert [e["event"] for e in events()] == ["fault_mute"]

    (tmp_path / "c").mkdir()
    noisy, events = _faults(tmp_path / "c", garble=1.0, delay_p=1.0, delay_s=0.3)
    garbled, delay = noisy.outgoing(reply)
    assert delay == 0.3 and len(garbled) == len(reply) and garbled != reply
    assert garbled.endswith(b"\n") and sum(a != b for a, b in zip(garbled, reply, strict=True)) <= 3
    assert [e["event"] for e in events()] == ["fault_garble", "fault_delay"]

    (tmp_path / "d").mkdir()
    hard, events = _faults(
        tmp_path / "d", drop=1.0, overcurrent_after=2, overcurrent_ma=999.0,
        disconnect_after=3, drop_replies_to=P.STOP,
    )  # fmt: skip
    assert hard.outgoing(reply) == (None, 0.0)
    hard.motion_command()
    assert hard.current(moving=True) is None
    hard.motion_command()
    assert hard.current(moving=False) is None and hard.current(moving=True) == 999.0
    assert hard.loses_reply_to(P.STOP) and not hard.loses_reply_to(P.PING)
    assert not hard.disconnects(2) and hard.disconnects(3)
    names = [e["event"] for e in events()]
    assert names == ["fault_drop", "overcurrent_injected", "fault_drop_reply", "fault_disconnect"]


@pytest.fixture(params=[WireParams, MujocoWireParams], ids=["pybullet", "mujoco"])
def motors(tmp_path, request):
    """The motors driving either simulator's wire."""
    wire = request.param()
    tree = phantoms.load(PhantomConfig(name="straight"))
    cfg = EmulatorConfig(tick_s=0.5 / wire.substeps, watchdog_s=0.5)
    event = EventLog(tmp_path / "events.jsonl")
    rng = np.random.default_rng(0)
    faults = FaultInjector(cfg.faults, rng, event)
    m = Motors(tree, cfg, wire, faults, rng, event)
    yield m
    m.sim.close()


def test_the_physics_loop_runs_a_move_for_its_duration_then_stops(motors):
    t = time.monotonic()
    start = motors.tel.insertion
    motors.command(4.0, 0.0, 1.0, t)  # 4 mm/s for 1 s
    assert motors.moving
    motors.last_rx = t + 0.5  # the host's keep-alive: no watchdog stop
    motors.tick(t + 0.5)
    assert motors.tel.insertion - start == pytest.approx(2.0, abs=0.3)
    motors.last_rx = t + 2.0
    motors.tick(t + 2.0)  # past its end: exactly 1 s was simulated
    assert not motors.moving
    assert motors.tel.insertion - start == pytest.approx(4.0, abs=0.3)
    # the current sensor low-pass filters the load: it settles to idle once the motors stop
    for k in range(1, 41):
        motors.last_rx = t + 2.0 + k * motors.cfg.tick_s
        motors.tick(motors.last_rx)
    assert motors.current_ma == pytest.approx(motors.cfg.idle_current_ma, abs=15)


def test_the_watchdog_stops_motors_the_host_left_running(motors):
    t = time.monotonic()
    motors.last_rx = t
    motors.command(4.0, 30.0, float("inf"), t)  # SPEED: until told otherwise
    motors.tick(t + 0.3)
    assert motors.moving and "WD" not in motors.flags
    start = motors.tel.insertion
    motors.tick(t + 3.0)  # silent for 3 s: stopped at 0.5 s
    assert not motors.moving and "WD" in motors.flags
    assert motors.tel.insertion - start == pytest.approx(0.8, abs=0.3)  # 0.2 s more, not 2.7
    events = [json.loads(x)["event"] for x in motors.event.path.read_text().splitlines()]
    assert events == ["watchdog_stop"]
    motors.command(1.0, 0.0, 0.5, t + 3.0)  # a new command clears the latched trip
    assert "WD" not in motors.flags


def test_the_firmware_answers_each_verb_and_a_retry_without_running_twice(motors):
    fw = Firmware(motors.cfg, motors, motors.faults, motors.event)
    hello = P.decode(fw.handle(P.encode(1, P.HELLO)))
    assert hello.verb == P.OK and hello.args[0] == FIRMWARE and "proto=1" in hello.args
    move = P.encode(2, P.MOVE, 4.0, 0.0, 500)
    first = fw.handle(move)
    assert P.decode(first).verb == P.OK and fw.faults.motion_commands == 1
    assert fw.handle(move) == first and fw.faults.motion_commands == 1  # from the cache
    status = P.RobotStatus.from_frame(P.decode(fw.handle(P.encode(3, P.STATUS))))
    assert status.moving and status.flags == ()
    too_fast = P.decode(fw.handle(P.encode(4, P.MOVE, 99.0, 0.0, 500)))
    assert too_fast.verb == P.ERR and too_fast.args[0] == "E06"
    assert P.decode(fw.handle(P.encode(5, "DANCE"))).args[0] == "E02"
    assert P.decode(fw.handle(b"6 PING*0000")).args[0] == "E01"  # a wrong checksum
    assert P.decode(fw.handle(P.encode(7, P.STOP))).verb == P.OK and not motors.moving
    assert fw.commands == 6  # every executed line but the retry and the garbled one


def test_routine_events_log_at_debug_and_every_event_reaches_the_event_file(tmp_path, caplog):
    import logging

    events = EventLog(tmp_path / "events.jsonl")
    with caplog.at_level(logging.INFO, logger="vasctk.robot.emulator"):
        events("motion_end", until=1.0)
        events("stop", by="host")
        events("watchdog_stop", silent_s=0.6)
    assert "watchdog_stop" in caplog.text
    assert "motion_end" not in caplog.text and "host" not in caplog.text
    written = [json.loads(line)["event"] for line in (tmp_path / "events.jsonl").open()]
    assert written == ["motion_end", "stop", "watchdog_stop"]
