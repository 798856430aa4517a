"""The real-robot path over a real pseudo-terminal: the emulator runs as its own process
(`vasctk robot emulate`), the driver, camera pipeline and env run in `vasctk` subprocesses
or in this process, exactly as with hardware."""

import json
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from vasctk.robot import protocol as P
from vasctk.robot.emulator import spawn

from .conftest import ctrl_c_delivered, slow, vasctk

SERIAL_ENV = ["env.action_interval=0.2", "obs.image_size=64"]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=slow(20))
        except subprocess.TimeoutExpired:
            proc.kill()


def _events(folder: Path) -> list[dict]:
    path = folder / "events.jsonl"
    return [json.loads(x) for x in path.read_text().splitlines()] if path.exists() else []


def _serial(ep: dict, calibration: Path) -> list[str]:
    return [
        "backend=serial",
        f"backend.port={ep['port']}",
        f"backend.camera={ep['camera']}",
        f"backend.calibration={calibration}",
        *SERIAL_ENV,
    ]


def _calibrate(ep_folder: Path) -> Path:
    out = ep_folder / "cal"
    res = vasctk("robot", "calibrate", f"calibrate.endpoint={ep_folder / 'endpoint.json'}",
                 f"out={out}")  # fmt: skip
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    assert (out / "calibration.json").is_file() and (out / "calibration_overlay.png").is_file()
    return out


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    """A fault-free emulator and its calibration, shared by the module's plain tests."""
    folder = tmp_path_factory.mktemp("emulator")
    proc, ep = spawn(folder)
    try:
        yield ep, _calibrate(folder), folder
    finally:
        _stop(proc)


def test_frames_carry_checksum_and_sequence_and_reject_corruption():
    assert P.checksum("123456789") == "29B1"  # the CRC-16/CCITT-FALSE check value
    line = P.encode(42, P.MOVE, 4.0, -20.0, 500)
    frame = P.decode(line)
    assert (frame.seq, frame.verb, frame.float_args(3)) == (42, "MOVE", (4.0, -20.0, 500.0))
    bad = bytearray(line)
    bad[4] ^= 0x01  # one flipped bit in the body
    with pytest.raises(P.ProtocolError, match="checksum mismatch"):
        P.decode(bytes(bad))
    st = P.RobotStatus(1000, 12.5, 90.0, 80.0, True, ("OC",))
    assert P.RobotStatus.from_frame(P.decode(P.encode(1, P.TEL, *st.args()))) == st


def test_camera_pipeline_finds_wire_and_tip_of_a_known_pose():
    from vasctk.config.compose import compose
    from vasctk.env.make import make_env
    from vasctk.robot import vision
    from vasctk.robot.render import WIRE_DIAMETER_MM, CameraModel, FrameRenderer

    env = make_env(compose(["phantom=fig1", "obs=state"]))
    cam = CameraModel()
    renderer = FrameRenderer(env.phantom, cam, seed=3)
    seg = vision.SegmentationConfig()
    reference, lumen, outset = renderer.calibration(seg)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for k in range(40):
        env.step(int(rng.choice([0, 0, 0, 1, 3])))  # mostly forward, some turning
        if k % 8 != 7:
            continue
        wire = env.telemetry.wire_points
        frame = renderer.roi_frame(wire)  # with lighting and sensor noise
        det = vision.find_tip(vision.wire_mask(frame, reference, seg, lumen), outset)
        truth = np.zeros(lumen.shape, np.uint8)
        px = cam.to_roi_px(env.phantom, wire)
        thick = int(round(WIRE_DIAMETER_MM * cam.px_per_mm))
        import cv2

        cv2.polylines(truth, [np.round(px).astype(np.int32).reshape(-1, 1, 2)], False, 1, thick)
        truth = truth.astype(bool)
        iou = (det.mask & truth).sum() / (det.mask | truth).sum()
        tip_error = np.linalg.norm(det.tip - cam.to_roi_px(env.phantom, env.telemetry.tip))
        assert iou > 0.6, (k, iou)
        assert tip_error < 3.0, (k, tip_error)
    env.close()


def test_an_episode_runs_end_to_end_over_the_serial_link(robot, tmp_path):
    ep, cal, _ = robot
    out = tmp_path / "rec"
    res = vasctk("record", *_serial(ep, cal), "policy=forward", "episodes=1",
                 "env.max_steps=10", f"out={out}")  # fmt: skip
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    from vasctk.recordings import Recording

    rec = Recording(out)
    assert len(rec) == 1 and rec.check() == []
    episode = rec.episode(0)
    steps = episode.arrays
    # commands went out, telemetry came back: the encoder advanced with forward commands
    assert np.all(steps["command"][:, 0] > 0)
    assert steps["insertion"][-1] - steps["insertion"][0] > 10 * 0.2 * 4.0 * 0.6
    # frames were captured and preprocessed: the wire channel shows the wire
    assert steps["obs"].shape[1:] == (2, 64, 64) and steps["obs"][:, 1].sum() > 0
    # the dense reward saw the tip advance along the correct path
    assert steps["reward_dense"].sum() > 0


def test_train_and_eval_run_on_the_serial_backend(robot, tmp_path):
    ep, cal, _ = robot
    run = tmp_path / "train"
    res = vasctk(
        "train", *_serial(ep, cal), "algo=sac_discrete", "train.total_steps=16",
        "train.sync_every=8", "algo.random_steps=8", "algo.learning_starts=8",
        "algo.batch_size=8", "algo.hidden_units=32", "env.max_steps=8", "train.progress=false",
        f"hydra.run.dir={run}",
    )  # fmt: skip
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    assert (run / "checkpoints" / "last.pt").is_file()
    res = vasctk("eval", f"run={run}", *_serial(ep, cal), "eval.episodes=1",
                 f"hydra.run.dir={tmp_path / 'eval'}")  # fmt: skip
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]


def _record_under_faults(folder: Path, faults: list[str], *record: str):
    """A fresh emulator with ``faults``, calibrated; ``vasctk record policy=forward`` on it
    into ``folder/rec``."""
    proc, ep = spawn(folder, *faults)
    try:
        cal = _calibrate(folder)
        return vasctk("record", *_serial(ep, cal), "policy=forward", *record,
                      f"out={folder / 'rec'}")  # fmt: skip
    finally:
        _stop(proc)


def test_garbled_dropped_and_delayed_replies_are_retried(tmp_path):
    faults = [
        "emulator.faults.garble=0.1",
        "emulator.faults.drop=0.05",
        "emulator.faults.delay_p=0.05",
        "emulator.faults.delay_s=0.6",
        "emulator.seed=1",
    ]
    # about 1 reply in 5 is lost or late: 7 tries make a failed command a 1e-5 event
    res = _record_under_faults(tmp_path, faults, "backend.retries=6", "backend.timeout_s=0.3",
                               "episodes=1", "env.max_steps=16")  # fmt: skip
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    kinds = {e["event"] for e in _events(tmp_path)}
    assert {"fault_garble", "fault_drop", "fault_delay"} <= kinds
    logs = res.stdout + res.stderr
    assert "garbled reply" in logs and "timeout" in logs  # the retries, named


def test_a_lost_link_ends_with_a_clear_error_and_keeps_the_recording(tmp_path):
    res = _record_under_faults(tmp_path, ["emulator.faults.disconnect_after=300"],
                               "episodes=20", "env.max_steps=6")  # fmt: skip
    out = tmp_path / "rec"
    assert res.returncode == 2, (res.stdout + res.stderr)[-3000:]
    assert "serial link lost" in res.stdout + res.stderr
    from vasctk.recordings import Recording

    rec = Recording(out)
    assert len(rec) >= 1
    for k in range(len(rec)):  # finished episodes intact (each checked against its sha256)
        assert rec.episode(k).steps > 0
    # a cut mid-episode leaves that episode's step log (a cut during a reset, none), and
    # that is all check() reports
    assert rec.info()["interrupted_episodes"] <= 1
    assert all("interrupted" in problem for problem in rec.check())


def test_over_current_stops_within_one_control_step_and_ends_the_episode(tmp_path):
    # a jam a few millimetres deeper than the reset brings the wire (about 16 mm): the
    # forward policy reaches it within the episode, the reset does not
    res = _record_under_faults(tmp_path, ["emulator.faults.overcurrent_beyond_mm=24"],
                               "episodes=1", "env.max_steps=40")  # fmt: skip
    out = tmp_path / "rec"
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    events = _events(tmp_path)
    injected = next(e["t"] for e in events if e["event"] == "overcurrent_injected")
    stop = next(e["t"] for e in events if e["event"] == "stop" and e["t"] >= injected)
    assert stop - injected < 0.2  # within one action interval
    from vasctk.recordings import Recording

    steps = Recording(out).episode(0).arrays
    assert bool(steps["terminated"][-1]) and len(steps["reward"]) < 40
    assert steps["reward_safe"][-1] == -200.0


def test_a_persistent_over_current_ends_the_run_with_an_error(tmp_path):
    res = _record_under_faults(tmp_path, ["emulator.faults.overcurrent_after=3"],
                               "episodes=20", "env.max_steps=40",
                               "backend.max_consecutive_safety_stops=3")  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 2, out[-3000:]
    assert "over-current" in out and "stopped 3 times in a row" in out
    assert "Traceback" not in out
    from vasctk.recordings import Recording

    assert len(Recording(tmp_path / "rec")) <= 3  # not 20 one-step episodes


def test_over_current_stops_while_resetting_are_counted_and_named(tmp_path):
    # from the first motion command on, every move reads over-current: the first reset
    # cannot move the wire, and the error says so instead of timing out on the camera
    res = _record_under_faults(tmp_path, ["emulator.faults.overcurrent_after=1"],
                               "episodes=5", "env.max_steps=10",
                               "backend.max_consecutive_safety_stops=3")  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 2, out[-3000:]
    assert "over-current" in out and "3 of them while resetting the wire" in out
    assert "check the camera" not in out and "Traceback" not in out


def test_a_fault_free_expert_episode_over_the_serial_link_reaches_the_target(tmp_path):
    """The emulator's wire at the simulator's own time step and forces: free insertion reads
    well below the current limit (at 20 ms ticks the same moves read 10-20x the force and
    the expert's episodes ended on the limit after 2-3 steps)."""
    proc, ep = spawn(tmp_path, "phantom=fork")
    try:
        cal = _calibrate(tmp_path)
        serial = [*_serial(ep, cal), "env.action_interval=0.5"]  # the paper's 0.5 s actions
        # no phantom=: the plate is the calibration's (made on the emulator's fork)
        res = vasctk("eval", "policy=expert", *serial, "eval.episodes=1",
                     "env.max_steps=150", f"hydra.run.dir={tmp_path / 'ev'}")  # fmt: skip
    finally:
        _stop(proc)
    out = res.stdout + res.stderr
    assert res.returncode == 0, out[-3000:]
    assert "above the" not in out  # no current-limit stop
    import pandas as pd

    episode = pd.read_csv(tmp_path / "ev" / "episodes.csv").iloc[0]
    assert episode.success and episode.max_force < 0.7e-3 * 1.5
    assert episode.phantom == "fork"  # labelled from the calibration, not phantom's default


def test_a_phantom_that_contradicts_the_calibration_is_refused_before_anything_runs(
    robot, tmp_path
):
    ep, cal, _ = robot  # the emulator runs the straight plate, and its calibration says so
    assert json.loads((cal / "calibration.json").read_text())["plate"] == "straight"
    out = tmp_path / "rec"
    res = vasctk("record", *_serial(ep, cal), "phantom=fork", "policy=forward",
                 "episodes=1", f"out={out}", f"hydra.run.dir={tmp_path / 'run'}")  # fmt: skip
    logs = res.stdout + res.stderr
    assert res.returncode == 2, logs[-3000:]
    assert "phantom=fork contradicts backend.calibration" in logs and "'straight'" in logs
    assert "Traceback" not in logs and not out.exists() and not (tmp_path / "run").exists()


def test_the_travel_limit_is_reported_once_not_ignored(tmp_path):
    # a target the tip never reaches: forward insertion runs into the end of the travel
    # (an emulator of its own: the shared one's wire would be left at the limit)
    # a short travel (20 mm) is reached in fewer steps than the wire's own length
    res = _record_under_faults(tmp_path, ["emulator.travel_mm=20"], "episodes=1",
                               "env.max_steps=25", "env.target_radius_px=0.01")  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 0, out[-3000:]
    assert out.count("at its travel limit") == 1


def test_the_watchdog_stops_the_motors_when_the_driver_is_killed(tmp_path):
    proc, ep = spawn(tmp_path)
    script = textwrap.dedent(f"""
        import time
        from vasctk.robot.driver import SerialRobot
        robot = SerialRobot({ep["port"]!r})
        robot.hello()
        robot.speed(3.0, 0.0)  # open-ended motion: only the watchdog can end it
        print("moving", flush=True)
        time.sleep(60)
    """)
    driver = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert driver.stdout.readline().strip() == "moving"
        time.sleep(1.0)  # keep-alives hold the watchdog off while the driver lives
        assert not any(e["event"] == "watchdog_stop" for e in _events(tmp_path))
        driver.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        driver.wait(timeout=slow(10))
        time.sleep(1.5)
        stops = [e for e in _events(tmp_path) if e["event"] == "watchdog_stop"]
        assert stops and stops[0]["t"] - killed < 0.5 + 0.25  # watchdog 0.5 s, ticks 20 ms
        from vasctk.robot.driver import SerialRobot

        check = SerialRobot(ep["port"])
        status = check.status()
        check.close()
        assert not status.moving and "WD" in status.flags
    finally:
        driver.kill()
        _stop(proc)


def test_a_move_ends_within_the_watchdog_period_when_the_robot_stops_answering(tmp_path):
    """The robot still hears the host (retries, keep-alives hold its watchdog off) but its
    replies stop: a 3 s move must still end within one watchdog period (0.5 s) of the last
    MOVE, because no MOVE is sent for longer than that."""
    from vasctk.robot.driver import RobotLinkError, SerialRobot

    proc, ep = spawn(tmp_path, "emulator.faults.mute_after_moves=2")
    robot = SerialRobot(ep["port"], timeout_s=0.2, retries=1)
    try:
        assert robot.hello()["watchdog_ms"] == "500" and robot.max_move_s == 0.5
        assert robot.move(2.0, 0.0, 0.1) == 0.1  # motion 1: runs out by itself
        time.sleep(0.3)
        assert robot.move(2.0, 0.0, 3.0) == 0.5  # motion 2: its reply is the last one
        with pytest.raises(RobotLinkError, match="no valid reply"):
            while True:
                robot.status()  # as SerialBackend polls during a move
        time.sleep(1.0)
    finally:
        robot.close()
        _stop(proc)
    events = _events(tmp_path)
    muted = next(e["t"] for e in events if e["event"] == "fault_mute")
    ends = [e["until"] for e in events if e["event"] == "motion_end"]
    assert len(ends) == 2 and ends[1] - muted < 0.5 + 0.05, (ends, muted)
    assert not any(e["event"] == "watchdog_stop" for e in events)  # the move's own bound


def test_a_stop_whose_reply_is_lost_is_reported_as_done_by_the_robots_status(tmp_path):
    """STOP runs on the robot but no reply to it arrives: the host must not log "could not
    stop" when the robot did stop; it asks the robot's status and says which it was."""
    from vasctk.robot.driver import RobotLinkError, SerialRobot

    proc, ep = spawn(tmp_path, "emulator.faults.drop_replies_to=STOP")
    robot = SerialRobot(ep["port"], timeout_s=0.2, retries=1)
    try:
        robot.hello()
        robot.speed(2.0, 0.0)  # open-ended: only the STOP (or the watchdog) ends it
        assert robot.status().moving
        with pytest.raises(RobotLinkError) as lost:
            robot.stop()
        said = robot.stop_outcome(lost.value)
        assert "was lost" in said and "the robot is stopped" in said, said
        assert not robot.status().moving
    finally:
        robot.close()
        _stop(proc)
    assert any(e["event"] == "fault_drop_reply" for e in _events(tmp_path))


def test_speeds_beyond_the_limits_are_never_sent(robot):
    from vasctk.robot.driver import Limits, SerialRobot

    ep, _, _ = robot
    driver = SerialRobot(ep["port"], limits=Limits(translation_mm_s=5.0, rotation_deg_s=90.0))
    try:
        before = driver.status()
        # 1000 mm/s would be refused by the robot (E06, a RobotFault): the driver clamps it
        driver.move(1000.0, -1000.0, 0.2)
        time.sleep(0.4)
        after = driver.status()
    finally:
        driver.close()
    assert 0.5 < after.position_mm - before.position_mm <= 5.0 * 0.2 + 0.1
    assert -90.0 * 0.2 - 1.0 <= after.angle_deg - before.angle_deg < -5.0


def test_a_refused_command_names_the_port_and_the_command(robot):
    from vasctk.robot import protocol as P
    from vasctk.robot.driver import RobotFault, SerialRobot

    ep, _, _ = robot
    driver = SerialRobot(ep["port"])
    try:  # past the driver's clamp, straight to the robot: its own limit refuses it (E06)
        with pytest.raises(RobotFault, match="E06") as err:
            driver.transact(P.MOVE, 1000.0, 0.0, 100)
    finally:
        driver.close()
    assert ep["port"] in str(err.value) and "MOVE 1000.0 0.0 100" in str(err.value)


def test_serial_backend_without_port_camera_or_calibration_names_them():
    res = vasctk("eval", "backend=serial", "policy=forward", "eval.episodes=1")
    assert res.returncode == 2
    assert "backend.port=<serial port>" in res.stdout + res.stderr


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ctrl_c_or_sigterm_mid_episode_stops_the_robot(robot, tmp_path, sig, status):
    ep, cal, folder = robot
    proc = subprocess.Popen(
        [sys.executable, "-m", "vasctk.cli", "record", *_serial(ep, cal), "policy=forward",
         "episodes=5", "env.max_steps=40", f"out={tmp_path / 'rec'}",
         f"hydra.run.dir={tmp_path / 'run'}"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        preexec_fn=ctrl_c_delivered,
    )  # fmt: skip
    deadline = time.monotonic() + slow(60)
    while not list((tmp_path / "rec").glob("ep_*.partial")):  # an episode is under way
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()[-2000:]
        time.sleep(0.05)
    time.sleep(0.5)
    # the clock before the signal: on a loaded machine this process can lose its core between
    # the two calls while the recorder stops the robot on the other one
    interrupted = time.monotonic()
    proc.send_signal(sig)
    proc.wait(timeout=slow(30))
    stops = [e for e in _events(folder) if e["event"] == "stop" and e["t"] >= interrupted]
    output = proc.stdout.read()
    assert proc.returncode == status, output[-2000:]  # a clean exit, as a shell expects
    assert "Traceback" not in output and "KeyboardInterrupt" not in output
    assert stops and stops[0]["t"] - interrupted < 1.0, (_events(folder)[-5:], output[-2000:])
