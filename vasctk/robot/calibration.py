"""Per-setup calibration: where the plate is in the camera image, where the outset and the
targets are, and the vessel map taken from a reference frame without the wire.

The vessel map becomes a phantom through the from-image loader, so the correct path,
Dijkstra distances and the dense reward work on the real plate as in simulation.
Stored as ``calibration.json`` next to ``reference.png`` (the ROI of the reference frame)
and ``vessel_mask.png``.
"""

from __future__ import annotations

import dataclasses
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from ..phantoms.mask import from_mask
from ..phantoms.tree import VesselTree
from .vision import SegmentationConfig, crop, vessel_mask

FORMAT_VERSION = 1


class CalibrationError(ValueError):
    """A calibration that cannot be used, with what to do about it."""


@dataclass
class Calibration:
    roi: list[int]  # [x, y, width, height] of the plate in the camera frame (px)
    outset_px: list[float]  # [column, row] in the ROI
    targets_px: list[list[float]]
    plate_width_mm: float
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    folder: Path = Path(".")
    # the plate's name: it labels the runs and recordings made through this calibration
    plate: str = "calibrated"

    @property
    def mm_per_px(self) -> float:
        return self.plate_width_mm / self.roi[2]

    def to_mm(self, px: np.ndarray) -> np.ndarray:
        """ROI pixel (column, row) → plate mm (x right, y up)."""
        px = np.asarray(px, np.float64)
        s = self.mm_per_px
        return np.stack([px[..., 0] * s, (self.roi[3] - px[..., 1]) * s], axis=-1)

    def to_px(self, mm: np.ndarray) -> np.ndarray:
        """Plate mm → ROI pixel (column, row): the inverse of ``to_mm``."""
        mm = np.asarray(mm, np.float64)
        s = self.mm_per_px
        return np.stack([mm[..., 0] / s, self.roi[3] - mm[..., 1] / s], axis=-1)

    def reference(self) -> np.ndarray:
        return _read(self.folder / "reference.png", "reference frame")

    def lumen(self) -> np.ndarray:
        return _read(self.folder / "vessel_mask.png", "vessel mask", cv2.IMREAD_GRAYSCALE) > 127

    def phantom(self) -> VesselTree:
        tree = from_mask(
            self.lumen(),
            (float(self.outset_px[0]), float(self.outset_px[1])),
            [(float(t[0]), float(t[1])) for t in self.targets_px],
            plate_width_mm=self.plate_width_mm,
            name=self.plate,
        )
        tree.name = self.plate
        return tree

    def save(self) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        data = dataclasses.asdict(self)
        data.pop("folder")
        data["format_version"] = FORMAT_VERSION
        path = self.folder / "calibration.json"
        path.write_text(json.dumps(data, indent=2))
        return path

    @classmethod
    def load(cls, folder: str | Path) -> Calibration:
        folder = Path(folder)
        path = folder / "calibration.json" if folder.is_dir() else folder
        if not path.is_file():
            raise CalibrationError(
                f"no calibration at '{folder}': run `vasctk robot calibrate ... out={folder}` "
                "first, then give backend.calibration=<that folder>"
            )
        try:
            data = json.loads(path.read_text())
            if data.pop("format_version", None) != FORMAT_VERSION:
                raise CalibrationError(
                    f"calibration '{path}' is not format {FORMAT_VERSION}: recalibrate"
                )
            seg = SegmentationConfig(**data.pop("segmentation", {}))
            return cls(**data, segmentation=seg, folder=path.parent)
        except (json.JSONDecodeError, TypeError) as e:
            raise CalibrationError(f"calibration '{path}' is unreadable ({e}): recalibrate") from e


def _read(path: Path, what: str, flags: int = cv2.IMREAD_COLOR) -> np.ndarray:
    img = cv2.imread(str(path), flags) if path.is_file() else None
    if img is None:
        raise CalibrationError(f"{what} '{path}' is missing or unreadable: recalibrate")
    return img


def calibrate(
    frame: np.ndarray,
    roi: list[int],
    outset_px: list[float],
    targets_px: list[list[float]],
    plate_width_mm: float,
    out: Path,
    segmentation: SegmentationConfig | None = None,
    plate: str = "calibrated",
) -> tuple[Calibration, Path]:
    """Calibrate from a reference frame (wire out of view). Writes the calibration and an
    overlay PNG (vessel map, correct path, outset, targets) for the user to check; fails,
    naming the problem, if the vessel map does not make a usable phantom. ``plate`` names
    the plate in the runs and recordings made through the calibration."""
    seg = segmentation or SegmentationConfig()
    if not re.fullmatch(r"[A-Za-z0-9._-]+", plate):
        raise CalibrationError(
            f"calibrate.plate={plate!r}: name the plate with letters, digits, '.', '_' or '-'"
        )
    if len(roi) != 4 or roi[2] <= 0 or roi[3] <= 0:
        raise CalibrationError(f"roi must be [x, y, width, height] in pixels, got {roi}")
    ref = crop(frame, roi)
    lumen = vessel_mask(ref, seg)
    if lumen.sum() < 100:
        raise CalibrationError(
            "no vessels found in the reference frame (HSV saturation > "
            f"{seg.vessel_min_saturation}): check the ROI and lighting, or lower "
            "segmentation.vessel_min_saturation"
        )
    cal = Calibration(list(map(int, roi)), list(outset_px), [list(t) for t in targets_px],
                      float(plate_width_mm), seg, Path(out), plate)  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out / "reference.png"), ref)
    cv2.imwrite(str(out / "vessel_mask.png"), lumen.astype(np.uint8) * 255)
    tree = cal.phantom()  # raises PhantomError naming what is wrong with the map or points
    cal.save()
    overlay = ref.copy()
    overlay[lumen] = (0.5 * overlay[lumen] + (0, 128, 0)).astype(np.uint8)
    px = cal.to_px(tree.correct_path(0).points)
    cv2.polylines(overlay, [np.round(px).astype(np.int32).reshape(-1, 1, 2)], False, (255, 0, 0), 2)
    cv2.circle(overlay, tuple(int(v) for v in outset_px), 6, (255, 160, 0), 2)
    for t in targets_px:
        cv2.drawMarker(overlay, tuple(int(v) for v in t), (0, 0, 255), cv2.MARKER_STAR, 14, 2)
    overlay_path = out / "calibration_overlay.png"
    cv2.imwrite(str(overlay_path), overlay)
    return cal, overlay_path
