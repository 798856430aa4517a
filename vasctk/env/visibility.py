"""How much of the tip's heading an image observation shows.

A bent tip steers by its roll: rolled, its heading in the plate's plane changes, and that heading
decides which daughter of a fork it enters. A learner on images can only choose the rotation if the
heading changes the picture. [`heading_visibility`][vasctk.env.visibility.heading_visibility] puts
the wire at one insertion, rolls it through a full turn, and measures how many wire-channel pixels
differ between rolls whose in-plane headings differ. A rendering in which headings tens of degrees
apart give the same image hides the decision from the learner.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..physics.backend import StartState
from .core import GuidewireEnv
from .spaces import ImageObservation, signed_angle


@dataclass
class HeadingVisibility:
    """Per roll: the tip's in-plane heading (deg, relative to the vessel) and wire image."""

    rolls_deg: np.ndarray
    headings_deg: np.ndarray
    wire_pixels: np.ndarray  # wire-channel pixels set, per roll
    image_size: int
    images: list[np.ndarray] = field(default_factory=list, repr=False)

    def pixel_change(self, min_heading_deg: float = 20.0) -> np.ndarray:
        """Wire pixels that differ between every pair of rolls whose headings differ by at
        least ``min_heading_deg``."""
        images = self.images
        out = []
        for i in range(len(images)):
            for j in range(i + 1, len(images)):
                if abs(self.headings_deg[i] - self.headings_deg[j]) >= min_heading_deg:
                    out.append(int(np.count_nonzero(images[i] != images[j])))
        return np.array(out, dtype=np.int64)

    @property
    def heading_span_deg(self) -> float:
        return float(self.headings_deg.max() - self.headings_deg.min())


def heading_visibility(
    env: GuidewireEnv, insertion_mm: float, n_rolls: int = 12
) -> HeadingVisibility:
    """Roll the wire through ``n_rolls`` angles of a full turn at ``insertion_mm`` and render
    each; the env's observation must be an image one."""
    observe = env.observe
    if not isinstance(observe, ImageObservation):
        raise ValueError("heading_visibility needs obs=image")
    rolls = np.linspace(0.0, 360.0, n_rolls, endpoint=False)
    headings, images = [], []
    for roll in rolls:
        tel = env.backend.reset(StartState(insertion=insertion_mm, rotation=np.radians(roll)))
        info = env.tracker.query(tel, 0.0)
        u = env.tracker.directions[info.path_index]
        d = np.asarray(tel.tip_direction, dtype=np.float64)[:2]
        headings.append(np.degrees(signed_angle(u, d)))
        images.append(observe.wire_image(tel).copy())
    return HeadingVisibility(
        rolls_deg=rolls,
        headings_deg=np.array(headings),
        wire_pixels=np.array([int(im.sum()) for im in images]),
        image_size=observe.size,
        images=images,
    )
