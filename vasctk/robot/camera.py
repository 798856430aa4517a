"""Frames from OpenCV capture: a device index, a video file, or a stream URL.

A live source (device or stream) is read by a thread that keeps only the newest frame, so
the observation after an action is a frame taken after the action, not one from a buffer
filled seconds ago. A video file is read frame by frame, one per request.
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

import cv2
import numpy as np

log = logging.getLogger(__name__)


class CameraError(RuntimeError):
    """The camera cannot be opened or stopped delivering frames."""


class Camera:
    def __init__(self, source: str, timeout_s: float = 3.0) -> None:
        self.source, self.timeout_s = source, timeout_s
        src: int | str = int(source) if source.strip().isdigit() else source
        self.live = not (isinstance(src, str) and Path(src).is_file())
        self._cap = cv2.VideoCapture(src)
        if not self._cap.isOpened():
            raise CameraError(
                f"cannot open camera '{source}': give backend.camera=<device index>, "
                "<video file> or <stream URL> (the emulator prints its stream URL)"
            )
        self._frame: np.ndarray | None = None
        self._stamp = 0.0
        self._cond = threading.Condition()
        self._running = True
        if self.live:
            self._thread = threading.Thread(target=self._read_loop, daemon=True)
            self._thread.start()

    def _read_loop(self) -> None:
        while self._running:
            ok, frame = self._cap.read()
            if not ok:
                time.sleep(0.01)
                continue
            with self._cond:
                self._frame, self._stamp = frame, time.monotonic()
                self._cond.notify_all()

    def frame_after(self, t: float) -> np.ndarray:
        """The first frame received after monotonic time ``t`` (live), or the next frame
        (file)."""
        if not self.live:
            ok, frame = self._cap.read()
            if not ok:
                raise CameraError(f"video '{self.source}' has no more frames")
            return frame
        deadline = time.monotonic() + self.timeout_s
        with self._cond:
            while self._frame is None or self._stamp <= t:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CameraError(
                        f"camera '{self.source}' sent no frame for {self.timeout_s:.1f} s"
                    )
                self._cond.wait(left)
            return self._frame

    def latest(self) -> np.ndarray:
        return self.frame_after(0.0)

    @classmethod
    def snapshot(cls, source: str) -> np.ndarray:
        """One frame from ``source``, the camera released again."""
        camera = cls(source)
        try:
            return camera.latest()
        finally:
            camera.close()

    def close(self) -> None:
        self._running = False
        if self.live:
            self._thread.join(timeout=1.0)
        self._cap.release()
