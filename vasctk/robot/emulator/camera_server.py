"""The camera: rendered colour frames of the plate and the wire, as an MJPEG stream over
HTTP (what an IP camera or ``ffmpeg``'s MJPEG output serves)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np


class CameraServer:
    """Renders ``frame()`` at ``fps`` and streams the latest JPEG to every client."""

    def __init__(self, frame: Callable[[], np.ndarray], fps: float, port: int = 0) -> None:
        self.frame, self.period = frame, 1.0 / fps
        self.jpeg = b""
        self._stop = threading.Event()
        self._serving = False
        self.http = ThreadingHTTPServer(("127.0.0.1", port), self._handler())
        self.url = f"http://127.0.0.1:{self.http.server_address[1]}/stream.mjpg"

    def start(self) -> None:
        threading.Thread(target=self._render_loop, daemon=True).start()
        threading.Thread(target=self.http.serve_forever, daemon=True).start()
        self._serving = True

    def render_once(self) -> None:
        ok, buf = cv2.imencode(".jpg", self.frame(), [cv2.IMWRITE_JPEG_QUALITY, 92])
        if ok:
            self.jpeg = buf.tobytes()

    def _render_loop(self) -> None:
        while not self._stop.is_set():
            self.render_once()
            time.sleep(self.period)

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        server = self

        class Stream(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                self.send_response(200)
                self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
                self.end_headers()
                try:
                    while not server._stop.is_set():
                        jpeg = server.jpeg
                        if jpeg:
                            self.wfile.write(
                                b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: "
                                + str(len(jpeg)).encode()
                                + b"\r\n\r\n"
                                + jpeg
                                + b"\r\n"
                            )
                        time.sleep(server.period)
                except (BrokenPipeError, ConnectionResetError):
                    pass

            def log_message(self, *args: object) -> None:
                pass

        return Stream

    def close(self) -> None:
        self._stop.set()
        if self._serving:  # shutdown() waits for serve_forever, which must have started
            self.http.shutdown()
        self.http.server_close()
