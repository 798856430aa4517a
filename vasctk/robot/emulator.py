"""A robot emulator: the vasctk protocol on a pseudo-terminal, physics from PyBullet, and a
camera stream of rendered colour frames over HTTP (MJPEG).

It behaves as the firmware of a real 2-DOF robot should: motion commands run in real time,
the watchdog stops the motors when the host falls silent, the motor current follows the
force on the wire, and a repeated sequence number is answered from the reply cache without
moving twice. Fault injection (garbled bytes, dropped or delayed replies, disconnect,
over-current) exercises the driver's error handling. Events (stops, watchdog trips, faults)
are appended as JSON lines to ``events.jsonl`` next to the endpoint file.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import os
import select
import subprocess
import sys
import threading
import time
import tty
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import cv2
import numpy as np

from ..config.backends import EmulatorConfig, WireParams
from ..phantoms.tree import VesselTree
from ..physics.backend import RobotCommand, StartState
from ..physics.pybullet_backend import PyBulletBackend
from . import protocol as P
from .render import CameraModel, FrameRenderer

log = logging.getLogger(__name__)
FIRMWARE = "vasctk-emu-1.0"


class _Motion:
    def __init__(self) -> None:
        self.v = 0.0  # mm/s
        self.w = 0.0  # deg/s
        self.start = 0.0  # monotonic time the motion was commanded
        self.until = 0.0  # monotonic end of a MOVE; inf for SPEED


class RobotEmulator:
    def __init__(self, tree: VesselTree, cfg: EmulatorConfig, wire: WireParams | None = None):
        self.cfg, self.tree = cfg, tree
        self.rng = np.random.default_rng(cfg.seed)
        wire = wire or WireParams()
        if cfg.tick_s <= 0:  # tick at the simulator's own time step
            cfg = dataclasses.replace(cfg, tick_s=0.5 / wire.substeps)
            self.cfg = cfg
        self.sim = PyBulletBackend(tree, dataclasses.replace(wire, substeps=cfg.substeps))
        # the wire starts withdrawn into the introducer, out of the camera's view
        self.tel = self.sim.reset(StartState(insertion=-5.0, rotation=0.0))
        self.travel = cfg.travel_mm or self.sim.wire_length - 5.0
        self.camera = CameraModel()
        self.renderer = FrameRenderer(tree, self.camera, seed=cfg.seed)
        self.motion = _Motion()
        self._simulated_to = time.monotonic()
        self._pending = 0.0
        self.flags: set[str] = set()  # latched protocol flags (P.FAULT_FLAGS)
        self._overcurrent_injected = False
        self.t0 = time.monotonic()
        self.last_rx = time.monotonic()
        self.lock = threading.Lock()
        self.commands = 0
        self.motion_commands = 0
        self.current_ma = self._filtered_ma = cfg.idle_current_ma
        self.running = True
        self._jpeg: bytes = b""
        self._cache: tuple[int, bytes] | None = None
        self._mute_next = self._muted = False
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # bytes pass through untouched (no echo, no line editing)
        self.port = os.ttyname(self.slave)
        self.events_path: Path | None = None
        self.http = ThreadingHTTPServer(("127.0.0.1", cfg.http_port), self._handler())
        self.camera_url = f"http://127.0.0.1:{self.http.server_address[1]}/stream.mjpg"

    # ------------------------------------------------------------------ bookkeeping
    def event(self, name: str, **data: object) -> None:
        rec = {"t": time.monotonic(), "event": name, **data}
        log.info("emulator: %s %s", name, data or "")
        if self.events_path is not None:
            with self.events_path.open("a") as f:
                f.write(json.dumps(rec) + "\n")

    def endpoint(self) -> dict:
        outset = self.camera.to_roi_px(self.tree, self.tree.nodes[self.tree.outset])
        targets = [self.camera.to_roi_px(self.tree, self.tree.nodes[t]) for t in self.tree.targets]
        return {
            "port": self.port,
            "camera": self.camera_url,
            "roi": self.camera.roi(self.tree),
            "outset_px": [round(float(v), 1) for v in outset],
            "targets_px": [[round(float(v), 1) for v in t] for t in targets],
            "plate_width_mm": float(self.tree.plate_size[0]),
            "pid": os.getpid(),
        }

    # ------------------------------------------------------------------ threads
    def _physics_loop(self) -> None:
        while self.running:
            time.sleep(self.cfg.tick_s)
            with self.lock:
                now = time.monotonic()
                m = self.motion
                if (m.v or m.w) and now - self.last_rx > self.cfg.watchdog_s:
                    self._advance(self.last_rx + self.cfg.watchdog_s)
                    self._halt()
                    self.flags.add("WD")
                    self.event("watchdog_stop", silent_s=round(now - self.last_rx, 3))
                force = self._advance(now)
                self.current_ma = self._current_reading(force, bool(m.v or m.w))

    def _advance(self, now: float) -> float:
        """Simulate the running motion up to ``now`` (in ticks; returns the peak force).

        Exactly the wall time the motion was active is simulated, so a loaded machine makes
        the loop late, not the wire short of its commanded travel."""
        m, force = self.motion, 0.0
        active = min(now, m.until) - max(self._simulated_to, m.start)
        self._simulated_to = now
        if (m.v or m.w) and active > 0:
            v = m.v
            pos = self.tel.insertion
            if (v > 0 and pos >= self.travel) or (v < 0 and pos <= -10.0):
                v = 0.0
                self.flags.add("LIM")
            # whole ticks only (a sliver of a step reads as a huge force); the remainder
            # carries over to the next call, at most one tick is lost when a motion ends
            self._pending = min(self._pending + active, 1.0)
            tick = self.cfg.tick_s
            while self._pending >= tick:
                self.tel = self.sim.step(RobotCommand(v, np.radians(m.w)), tick)
                force = max(force, self.tel.force)
                self._pending -= tick
        if now >= m.until:
            if m.v or m.w:
                self.event("motion_end", until=m.until)  # a MOVE ran its duration out
            self._halt()
        return force

    def _current_reading(self, force_n: float, moving: bool) -> float:
        """What the current sensor reads this tick (mA). The motor's current follows the
        force on the wire; the sensor low-pass filters it (motor inductance, filter), so the
        start of a motion does not read as a jam and a sustained load does. An injected
        over-current replaces the reading while the motors run."""
        cfg = self.cfg
        load = cfg.ma_per_newton * force_n if moving else 0.0
        current = cfg.idle_current_ma + load + self.rng.normal(0.0, cfg.current_noise_ma)
        a = cfg.tick_s / (cfg.current_filter_s + cfg.tick_s)
        self._filtered_ma += a * (current - self._filtered_ma)
        inject = cfg.faults.overcurrent_after
        if moving and inject and self.motion_commands >= inject:
            if not self._overcurrent_injected:
                self._overcurrent_injected = True
                self.event("overcurrent_injected", current_ma=cfg.faults.overcurrent_ma)
            return float(cfg.faults.overcurrent_ma)
        return float(self._filtered_ma)

    def _halt(self) -> None:
        self.motion.v = self.motion.w = 0.0
        self.motion.until = 0.0
        self._pending = 0.0

    def _handler(self):
        emu = self

        class Stream(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                self.send_response(200)
                self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
                self.end_headers()
                period = 1.0 / emu.cfg.fps
                try:
                    while emu.running:
                        jpeg = emu._jpeg
                        if jpeg:
                            self.wfile.write(
                                b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: "
                                + str(len(jpeg)).encode()
                                + b"\r\n\r\n"
                                + jpeg
                                + b"\r\n"
                            )
                        time.sleep(period)
                except (BrokenPipeError, ConnectionResetError):
                    pass

            def log_message(self, *args: object) -> None:
                pass

        return Stream

    def _camera_loop(self) -> None:
        period = 1.0 / self.cfg.fps
        while self.running:
            with self.lock:
                wire = None if self.tel.wire_points is None else self.tel.wire_points.copy()
            frame = self.renderer.render(wire)
            ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, 92])
            if ok:
                self._jpeg = buf.tobytes()
            time.sleep(period)

    # ------------------------------------------------------------------ protocol
    def handle(self, line: bytes) -> bytes:
        """The reply to one received line."""
        try:
            frame = P.decode(line)
        except P.ProtocolError as e:
            head = line.split(b" ", 1)[0]
            seq = int(head) if head.isdigit() else 0
            self.event("bad_frame", error=str(e))
            return P.encode(seq, P.ERR, "E01", "bad checksum or framing")
        self.last_rx = time.monotonic()
        if self._cache is not None and self._cache[0] == frame.seq:
            return self._cache[1]  # a retry: answer again, do not execute twice
        self.commands += 1
        reply = self._execute(frame)
        if frame.verb == self.cfg.faults.drop_replies_to:
            self.event("fault_drop_reply", verb=frame.verb)
            reply = b""  # executed; its reply (and a retry's) never leaves
        self._cache = (frame.seq, reply)
        return reply

    def _execute(self, f: P.Frame) -> bytes:
        cfg = self.cfg
        with self.lock:
            if f.verb == P.HELLO:
                return P.encode(f.seq, P.OK, FIRMWARE, f"proto={P.PROTOCOL_VERSION}",
                                f"watchdog_ms={int(cfg.watchdog_s * 1000)}")  # fmt: skip
            if f.verb == P.PING:
                return P.encode(f.seq, P.OK)
            if f.verb == P.STOP:
                self._advance(time.monotonic())
                self._halt()
                self.event("stop", by="host")
                return P.encode(f.seq, P.OK)
            if f.verb == P.RESET:
                self.flags.clear()
                return P.encode(f.seq, P.OK)
            if f.verb == P.STATUS:
                st = P.RobotStatus(
                    int((time.monotonic() - self.t0) * 1000),
                    self.tel.insertion,
                    np.degrees(self.tel.rotation),
                    self.current_ma,
                    bool(self.motion.v or self.motion.w),
                    tuple(sorted(self.flags)),
                )
                return P.encode(f.seq, P.TEL, *st.args())
            if f.verb in (P.MOVE, P.SPEED):
                try:
                    v, w = f.float_args(2)
                    ms = f.float_args(3)[2] if f.verb == P.MOVE else 0.0
                except P.ProtocolError as e:
                    return P.encode(f.seq, P.ERR, "E03", str(e).replace(" ", "_"))
                if abs(v) > cfg.max_translation_mm_s or abs(w) > cfg.max_rotation_deg_s:
                    return P.encode(f.seq, P.ERR, "E06", "speed_outside_limits")
                self.motion_commands += 1
                if self.motion_commands == cfg.faults.mute_after_moves:
                    self._mute_next = True
                now = time.monotonic()
                self._advance(now)  # the running motion up to now, then the new one
                self.motion.v, self.motion.w, self.motion.start = v, w, now
                self.motion.until = now + ms / 1000.0 if f.verb == P.MOVE else float("inf")
                self.flags.discard("WD")
                return P.encode(f.seq, P.OK)
        return P.encode(f.seq, P.ERR, "E02", "unknown_command")

    def _send(self, reply: bytes) -> None:
        faults = self.cfg.faults
        if self._muted or not reply:
            return
        if self._mute_next:
            self._muted = True
            self.event("fault_mute", after_moves=self.motion_commands)
        if faults.drop and self.rng.random() < faults.drop:
            self.event("fault_drop")
            return
        if faults.garble and self.rng.random() < faults.garble:
            b = bytearray(reply)
            for i in self.rng.choice(len(b) - 1, size=min(3, len(b) - 1), replace=False):
                b[i] = int(self.rng.integers(33, 127))
            reply = bytes(b)
            self.event("fault_garble")
        if faults.delay_p and self.rng.random() < faults.delay_p:
            self.event("fault_delay", delay_s=faults.delay_s)
            threading.Timer(faults.delay_s, lambda: self._write(reply)).start()
            return
        self._write(reply)

    def _write(self, data: bytes) -> None:
        # the host may be gone; the watchdog takes care of the motors then
        with contextlib.suppress(OSError):
            os.write(self.master, data)

    def serve(self) -> None:
        """Run until stopped (SIGINT/SIGTERM) or an injected disconnect."""
        if self.cfg.endpoint:
            path = Path(self.cfg.endpoint)
            path.parent.mkdir(parents=True, exist_ok=True)
            self.events_path = path.parent / "events.jsonl"
            tmp = path.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.endpoint(), indent=2))
            tmp.replace(path)  # readers never see a half-written file
        threads = [
            threading.Thread(target=self._physics_loop, daemon=True),
            threading.Thread(target=self._camera_loop, daemon=True),
            threading.Thread(target=self.http.serve_forever, daemon=True),
        ]
        for t in threads:
            t.start()
        log.info("robot emulator on %s, camera %s", self.port, self.camera_url)
        buf = b""
        try:
            while self.running:
                ready, _, _ = select.select([self.master], [], [], 0.1)
                if not ready:
                    continue
                try:
                    buf += os.read(self.master, 4096)
                except OSError:
                    time.sleep(0.05)
                    continue
                while b"\n" in buf:
                    line, buf = buf.split(b"\n", 1)
                    if not line.strip():
                        continue
                    reply = self.handle(line)
                    n = self.cfg.faults.disconnect_after
                    if n and self.commands >= n:
                        self.event("fault_disconnect", after_commands=self.commands)
                        with self.lock:
                            self._halt()
                        self.close()
                        return
                    self._send(reply)
        finally:
            self.close()

    def close(self) -> None:
        if not self.running:
            return
        self.running = False
        self.http.shutdown()
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)


def spawn(folder: Path, *overrides: str, timeout_s: float = 60.0) -> tuple[subprocess.Popen, dict]:
    """``vasctk robot emulate phantom=straight`` as a process of its own, as a real robot is;
    returns it and its endpoint (port, camera URL, calibration hints) once it serves.
    Its events go to ``folder/events.jsonl``, its output to ``folder/emulator.log``."""
    folder = Path(folder)
    endpoint, log_path = folder / "endpoint.json", folder / "emulator.log"
    with log_path.open("w") as out:  # a file, not a pipe nobody drains
        proc = subprocess.Popen(
            [sys.executable, "-m", "vasctk.cli", "robot", "emulate", "phantom=straight",
             f"emulator.endpoint={endpoint}", f"hydra.run.dir={folder / 'run'}", *overrides],
            stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
    deadline = time.monotonic() + timeout_s
    while not endpoint.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"emulator did not start: {log_path.read_text()[-2000:]}")
        time.sleep(0.1)
    return proc, json.loads(endpoint.read_text())
