"""Episode videos: the overhead view of the plate like the paper's test video.

Vessels grey, the correct path green, the target red, the wire yellow; a caption with the
step, the last reward and the running total. WebM (VP9, which browsers play) through
OpenCV's FFmpeg by default; MP4 (``mp4v``, which most browsers do not) with
``eval.video_format=mp4``; GIF with ``eval.video_format=gif`` through Pillow.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..env.multi import Env

SIZE = 480


# eval.video_format -> OpenCV fourcc ("" for GIF, which Pillow writes)
VIDEO_FORMATS = {"webm": "VP90", "mp4": "mp4v", "gif": ""}
VIDEO_FORMAT_HINT = "use webm (VP9: plays in browsers), mp4 or gif"


class EpisodeVideo:
    """Collects frames of one episode; ``write`` saves them."""

    def __init__(self, env: Env, size: int = SIZE) -> None:
        tree = env.phantom
        self.env, self.size = env, size
        self.sx = size / tree.plate_size[0]
        self.sy = size / tree.plate_size[1]
        lumen = tree.lumen_mask(size, size)
        base = np.full((size, size, 3), 20, np.uint8)
        base[lumen > 0] = (90, 90, 90)
        path = self._px(env.tracker.points)
        cv2.polylines(base, [path], False, (60, 170, 60), 2, cv2.LINE_AA, 4)
        target = self._px(env.tracker.target_xy[None])[0, 0] >> 4
        radius = max(3, int(round(env.tracker.target_radius_mm * self.sx)))
        cv2.circle(base, tuple(int(v) for v in target), radius, (40, 40, 220), 2, cv2.LINE_AA)
        self.base = base
        self.frames: list[np.ndarray] = []
        self.total = 0.0

    def _px(self, xy: np.ndarray) -> np.ndarray:
        px = self.env.phantom.to_pixels(xy, self.sx, self.sy, self.size)
        return np.round(px * 16).astype(np.int32).reshape(-1, 1, 2)

    def add(self, step: int, reward: float | None = None) -> None:
        frame = self.base.copy()
        tel = self.env.telemetry
        if tel is not None and tel.wire_points is not None:
            cv2.polylines(
                frame, [self._px(tel.wire_points)], False, (0, 220, 240), 2, cv2.LINE_AA, 4
            )
        if reward is not None:
            self.total += reward
        text = f"step {step}" + (
            f"   r {reward:+.1f}   total {self.total:+.1f}" if reward is not None else ""
        )
        cv2.putText(
            frame, text, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA
        )
        self.frames.append(frame)

    def write(self, path: Path, fps: float = 4.0) -> Path:
        """Write ``path`` (.webm, .mp4 or .gif); 4 fps is 2× real time at the paper's 0.5 s
        action."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".gif":
            from PIL import Image

            images = [Image.fromarray(f[..., ::-1]) for f in self.frames]
            images[0].save(
                path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
            )
            return path
        fourcc = VIDEO_FORMATS.get(path.suffix.lstrip("."), "")
        if not fourcc:
            raise ValueError(f"{path}: eval.video_format: {VIDEO_FORMAT_HINT}")
        writer = cv2.VideoWriter(
            str(path), cv2.VideoWriter.fourcc(*fourcc), fps, (self.size, self.size)
        )
        if not writer.isOpened():
            raise RuntimeError(f"OpenCV cannot write {path}: use eval.video_format=gif")
        for f in self.frames:
            writer.write(f)
        writer.release()
        return path
