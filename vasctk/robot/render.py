"""Colour camera frames of a phantom and a wire, as an overhead camera would see the plate.

The robot emulator streams these, and tests use them as ground truth for the camera
pipeline: the wire's pose is known exactly, so the detected mask and tip can be checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..phantoms.tree import VesselTree
from .vision import SegmentationConfig, crop, vessel_mask

PLATE_BGR = (196, 200, 204)  # grey resin
VESSEL_BGR = (60, 55, 185)  # red-dyed fluid in the lumen
WIRE_BGR = (40, 40, 46)  # dark guidewire
WIRE_DIAMETER_MM = 0.9


@dataclass
class CameraModel:
    """A fixed camera square above the plate: ``px_per_mm`` resolution, the plate framed by
    ``margin_px`` of table, and lighting that varies (vignetting, flicker, sensor noise)."""

    px_per_mm: float = 3.2
    margin_px: int = 24
    noise_sigma: float = 4.0
    flicker: float = 0.06  # relative brightness change from frame to frame (uniform ±)
    vignette: float = 0.12  # relative darkening at the corners

    def roi(self, tree: VesselTree) -> list[int]:
        """The plate's rectangle in the frame: [x, y, width, height] (px)."""
        w, h = tree.plate_size
        return [
            self.margin_px,
            self.margin_px,
            int(round(w * self.px_per_mm)),
            int(round(h * self.px_per_mm)),
        ]

    def frame_size(self, tree: VesselTree) -> tuple[int, int]:
        _, _, w, h = self.roi(tree)
        return w + 2 * self.margin_px, h + 2 * self.margin_px

    def to_roi_px(self, tree: VesselTree, xy_mm: np.ndarray) -> np.ndarray:
        """Plate mm → ROI pixel (column, row), row 0 at the plate's top edge."""
        xy = np.asarray(xy_mm, np.float64)
        return np.stack(
            [xy[..., 0] * self.px_per_mm, (tree.plate_size[1] - xy[..., 1]) * self.px_per_mm],
            axis=-1,
        )


class FrameRenderer:
    """Draws frames for one phantom; the static plate image is made once."""

    def __init__(self, tree: VesselTree, camera: CameraModel, seed: int = 0) -> None:
        self.tree, self.cam = tree, camera
        self.rng = np.random.default_rng(seed)
        fw, fh = camera.frame_size(tree)
        x, y, w, h = camera.roi(tree)
        base = np.empty((fh, fw, 3), np.float32)
        base[:] = (120, 124, 128)  # the table around the plate
        base[y : y + h, x : x + w] = PLATE_BGR
        lumen = cv2.resize(tree.lumen_mask(w, h), (w, h), interpolation=cv2.INTER_NEAREST)
        plate = base[y : y + h, x : x + w]
        plate[lumen.astype(bool)] = VESSEL_BGR
        yy, xx = np.mgrid[0:fh, 0:fw].astype(np.float32)
        r2 = ((xx - fw / 2) / (fw / 2)) ** 2 + ((yy - fh / 2) / (fh / 2)) ** 2
        self._shading = (1.0 - camera.vignette * r2 / 2.0)[..., None]
        self._base = base

    def wire_px(self, wire_xy_mm: np.ndarray) -> np.ndarray:
        """The wire's centerline in frame pixels."""
        roi_px = self.cam.to_roi_px(self.tree, wire_xy_mm)
        return roi_px + self.cam.margin_px

    def render(self, wire_xy_mm: np.ndarray | None, noise: bool = True) -> np.ndarray:
        img = self._base.copy()
        if wire_xy_mm is not None and len(wire_xy_mm) >= 2:
            pts = np.round(self.wire_px(wire_xy_mm) * 16).astype(np.int32).reshape(-1, 1, 2)
            thick = max(1, int(round(WIRE_DIAMETER_MM * self.cam.px_per_mm)))
            cv2.polylines(img, [pts], False, WIRE_BGR, thick, cv2.LINE_AA, 4)
        img *= self._shading
        if noise:
            img *= 1.0 + self.rng.uniform(-self.cam.flicker, self.cam.flicker)
            img += self.rng.normal(0.0, self.cam.noise_sigma, img.shape).astype(np.float32)
        return np.clip(img, 0, 255).astype(np.uint8)

    def roi_frame(self, wire_xy_mm: np.ndarray | None, noise: bool = True) -> np.ndarray:
        """A frame cropped to the plate, as the pipeline sees it."""
        return crop(self.render(wire_xy_mm, noise), self.cam.roi(self.tree))

    def calibration(self, seg: SegmentationConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What calibrating this camera gives: the reference ROI (no wire), the vessel map
        segmented from it, and the outset in ROI pixels."""
        reference = self.roi_frame(None)
        outset = self.cam.to_roi_px(self.tree, self.tree.nodes[self.tree.outset])
        return reference, vessel_mask(reference, seg), outset
