"""Action sets (robot commands) and observations (images or path-following features)."""

from __future__ import annotations

import cv2
import numpy as np
from typing_extensions import assert_never  # typing's from Python 3.11

from ..config.schema import ActionConfig, ObsConfig
from ..phantoms.tracking import PathTracker, StepInfo
from ..phantoms.tree import VesselTree
from ..physics.backend import RobotCommand, Telemetry

DISCRETE_ACTION_NAMES = [
    f"{t}+{r}"
    for t in ("forward", "backward")
    for r in ("static", "ccw_slow", "ccw_fast", "cw_slow", "cw_fast")
]


# the paper's action numbers: forward + rotation offset, backward + rotation offset
FORWARD, BACKWARD = 0, 5
# offsets within a translation's five rotations (static, CCW slow, CCW fast, CW slow, CW fast)
ROTATION_OFFSET = {(1, False): 1, (1, True): 2, (-1, False): 3, (-1, True): 4}


class DiscreteActions:
    """The paper's 10 actions: {forward, backward} × {static, CCW slow/fast, CW slow/fast}
    (``FORWARD``, ``BACKWARD`` + ``ROTATION_OFFSET``); speeds, so an action's travel is
    speed × ``env.action_interval``."""

    n = 10

    def __init__(self, cfg: ActionConfig) -> None:
        self.cfg = cfg
        s, f = np.radians(cfg.rotation_slow), np.radians(cfg.rotation_fast)
        self.rotations = [0.0, s, f, -s, -f]
        self.v = cfg.translation_speed

    def command(self, action: int) -> RobotCommand:
        a = int(action)
        if not 0 <= a < self.n:
            raise ValueError(f"discrete action must be in 0..9, got {action}")
        return RobotCommand(self.v if a < 5 else -self.v, self.rotations[a % 5])

    def as_vector(self, action: int) -> np.ndarray:
        """(translation, rotation) in [-1, 1], for the previous-action feature."""
        c = self.command(action)
        return np.array([np.sign(c.translation_speed), c.rotation_speed / max(self.rotations)])


class ContinuousActions:
    """a ∈ [-1, 1]²: translation and rotation per action, scaled by the configured bounds."""

    def __init__(self, cfg: ActionConfig, interval: float) -> None:
        self.max_t, self.max_r, self.interval = cfg.max_translation, cfg.max_rotation, interval
        self.cfg = cfg

    def command(self, action: np.ndarray) -> RobotCommand:
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(2), -1.0, 1.0)
        return RobotCommand(a[0] * self.max_t / self.interval, a[1] * self.max_r / self.interval)

    def action_for(self, command: RobotCommand) -> np.ndarray:
        """The action in [-1, 1]² that gives ``command`` (clipped to the bounds): the inverse
        of ``command``, so a discrete command can be replayed through this space."""
        a = np.array(
            [
                command.translation_speed * self.interval / self.max_t,
                command.rotation_speed * self.interval / self.max_r,
            ]
        )
        return np.clip(a, -1.0, 1.0)

    def as_vector(self, action: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(action, dtype=np.float64).reshape(2), -1.0, 1.0)


def make_actions(cfg: ActionConfig, interval: float) -> DiscreteActions | ContinuousActions:
    match cfg.kind:
        case "discrete":
            return DiscreteActions(cfg)
        case "continuous":
            return ContinuousActions(cfg, interval)
    assert_never(cfg.kind)


class ImageObservation:
    """Binary images from a fixed overhead view (paper Fig. 2): the vessel channel, then the
    guidewire channel of this step and of the ``frames − 1`` steps before it.

    ``frames=1, tip_marker_px=0`` is the paper's 2 × S × S observation. Two options make the
    fork decision visible where a one-pixel wire hides it (see ``visibility``):
    ``tip_marker_px`` draws a line that long from the tip along its heading, as a camera sees
    a radiopaque tip that is longer than one pixel is wide; ``frames=2`` shows the last
    action's effect, which tells a roll that turns the heading one way from its mirror image
    (the tip tilted up or down out of the plane looks the same from above).
    """

    def __init__(self, tree: VesselTree, size: int, frames: int = 1, tip_marker_px: int = 0):
        self.tree, self.size = tree, size
        self.frames, self.tip_marker_px = frames, tip_marker_px
        self.vessel = tree.lumen_mask(size, size)
        self.sx = size / tree.plate_size[0]
        self.sy = size / tree.plate_size[1]
        self.shape = (1 + frames, size, size)
        self._history: list[np.ndarray] = []

    def wire_image(self, tel: Telemetry) -> np.ndarray:
        """The wire channel: a camera's segmented mask where there is one (the paper's
        preprocessed frame), else the backend's centerline drawn one pixel wide."""
        if tel.wire_mask is not None:
            # area-average, so a wire thinner than one output pixel is not lost
            img = cv2.resize(
                tel.wire_mask.astype(np.float32), (self.size, self.size),
                interpolation=cv2.INTER_AREA,
            )  # fmt: skip
            img = (img > 0.15).astype(np.uint8)
        else:
            img = np.zeros((self.size, self.size), np.uint8)
            if tel.wire_points is not None:
                px = self.tree.to_pixels(tel.wire_points, self.sx, self.sy, self.size)
                pts = np.round(px * 16).astype(np.int32).reshape(-1, 1, 2)
                cv2.polylines(img, [pts], False, 1, 1, cv2.LINE_8, 4)
        if self.tip_marker_px:
            self._draw_tip_marker(img, tel)
        return img

    def _draw_tip_marker(self, img: np.ndarray, tel: Telemetry) -> None:
        d = np.asarray(tel.tip_direction, dtype=np.float64)[:2]
        norm = np.linalg.norm(d)
        if norm < 1e-9:
            return
        tip = np.asarray(tel.tip, dtype=np.float64)[:2]
        a = self.tree.to_pixels(tip[None], self.sx, self.sy, self.size)[0]
        # plate y is up, image rows down: flip the heading's y to draw it in pixels
        b = a + self.tip_marker_px * np.array([d[0], -d[1]]) / norm
        pts = np.round(np.stack([a, b]) * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts], False, 1, 1, cv2.LINE_8, 4)

    def reset(self) -> None:
        """A new episode: the frame history starts again."""
        self._history = []

    def __call__(self, tel: Telemetry, info: StepInfo, prev_action: np.ndarray) -> np.ndarray:
        wire = self.wire_image(tel)
        if self.frames == 1:
            return np.stack([self.vessel, wire])
        # an episode's first frame stands in for the frames before it
        self._history = [wire, *self._history][: self.frames]
        frames = self._history + [self._history[-1]] * (self.frames - len(self._history))
        return np.stack([self.vessel, *frames])


STATE_FEATURES = [
    "vessel_radius_near",
    "curvature_near",
    "vessel_radius_future",
    "curvature_future",
    "alignment",
    "deviation",
    "offset_normal",
    "tip_movement",
    "rotation_change",
    "bend_energy",
    "previous_translation",
    "previous_rotation",
]
# not in the thesis's Table 3.4; obs.signed_features=false leaves them out
SIGNED_FEATURES = ["heading_error", "path_turn_future", "heading_change"]


def signed_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad, + counter-clockwise) that turns direction ``a`` onto ``b`` in the plane."""
    return float(np.arctan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]))


class StateObservation:
    """Path-following features for one device, after the thesis's Table 3.4 (mm, rad), and
    three signed ones.

    The thesis's alignment and curvatures are unsigned: a tip 20° left of the path and one
    20° right of it look the same, and so do a fork's two daughters, so which way to roll is
    not in them. ``heading_error`` (tip heading relative to the path here) and
    ``path_turn_future`` (how the path turns between here and the look-ahead point) carry the
    side. ``heading_change`` (how the tip's heading turned over the last action) tells which
    way a roll turns it: a tip tilted up or down out of the plane looks the same from above,
    but turns opposite ways under the same roll. ``signed=False`` gives the thesis's set.
    Raw values: ``algo.normalize_obs=true`` scales them with a running normaliser (the
    thesis's choice); without it the learner sees them unscaled.
    """

    def __init__(
        self, tracker: PathTracker, future_mm: float, signed: bool = False, frames: int = 1
    ) -> None:
        self.tracker, self.signed, self.frames = tracker, signed, frames
        self.ahead = max(1, int(round(future_mm / tracker.spacing)))
        one = STATE_FEATURES + (SIGNED_FEATURES if signed else [])
        self.names = one + [f"{n}@t-{k}" for k in range(1, frames) for n in one]
        self.shape = (len(self.names),)
        self._last_heading: np.ndarray | None = None
        self._history: list[np.ndarray] = []

    def reset(self) -> None:
        """A new episode: no heading change before its first step, no earlier features."""
        self._last_heading = None
        self._history = []

    def __call__(self, tel: Telemetry, info: StepInfo, prev_action: np.ndarray) -> np.ndarray:
        tr = self.tracker
        i = info.path_index
        j = min(i + self.ahead, len(tr.points) - 1)
        u = tr.directions[i]
        u_next = tr.directions[min(i + 1, len(tr.points) - 1)]
        tip_dir = np.asarray(tel.tip_direction, dtype=np.float64)[:2]
        alignment = float(np.dot(tip_dir, u))
        last, self._last_heading = self._last_heading, tip_dir
        turned = signed_angle(last, tip_dir) if last is not None else 0.0
        d = info.tip - tr.points[i]
        n = u_next - u
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-9 else np.array([-u[1], u[0]])
        # The thesis's binormal offset is left out: in a planar phantom it is the height in the
        # channel, which no camera from above sees.
        features = [
            tr.radius[i],
            tr.curvature[i],
            tr.radius[j],
            tr.curvature[j],
            alignment,
            info.deviation,
            float(np.dot(d, n)),
            info.tip_movement,
            info.rotation_change,
            info.bend_energy,
            prev_action[0],
            prev_action[1],
        ]
        if self.signed:
            features += [signed_angle(u, tip_dir), signed_angle(u, tr.directions[j]), turned]
        now = np.array(features, dtype=np.float32)
        if self.frames == 1:
            return now
        # an episode's first vector stands in for the steps before it
        self._history = [now, *self._history][: self.frames]
        stack = self._history + [self._history[-1]] * (self.frames - len(self._history))
        return np.concatenate(stack)


Observation = ImageObservation | StateObservation


def make_observation(cfg: ObsConfig, tree: VesselTree, tracker: PathTracker) -> Observation:
    match cfg.kind:
        case "image":
            return ImageObservation(tree, cfg.image_size, cfg.frames, cfg.tip_marker_px)
        case "state":
            return StateObservation(tracker, cfg.future_mm, cfg.signed_features, cfg.frames)
    assert_never(cfg.kind)
