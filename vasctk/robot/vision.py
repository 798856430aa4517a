"""Camera frames → the paper's observation: vessel and guidewire masks, and the wire's tip.

The pipeline for one frame (Li et al. Fig. 2): crop the region of interest (the plate),
segment the wire against a reference frame taken without it (or by a darkness threshold),
clean the mask with morphology, and resize. The tip is the wire pixel farthest *along the
wire* (geodesic distance inside the mask) from the pixel nearest the outset, which is where
the wire enters the plate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra


@dataclass
class SegmentationConfig:
    """How vessel and wire are told apart in a colour frame.

    ``mode``: ``difference`` (wire = pixels darker than in the reference frame by more than
    ``wire_threshold`` grey levels, after matching the frames' brightness) or ``threshold``
    (wire = grey level below ``wire_threshold``). The vessel map (calibration) is the set of
    pixels whose HSV saturation exceeds ``vessel_min_saturation`` (dyed fluid on a grey plate).
    """

    mode: str = "difference"
    wire_threshold: int = 30
    vessel_min_saturation: int = 70
    open_px: int = 1  # opening kernel radius: removes speckle
    close_px: int = 2  # closing kernel radius: bridges a wire broken by glare
    min_wire_px: int = 15  # fewer pixels than this: no wire in view


@dataclass
class WireDetection:
    """One frame's wire, in ROI pixels (column, row)."""

    mask: np.ndarray  # bool, ROI resolution
    tip: np.ndarray | None  # (2,) px, None if no wire is in view
    direction: np.ndarray | None  # unit (2,) in image axes, pointing out of the tip
    centerline: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # outset → tip


def _disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def crop(frame: np.ndarray, roi: list[int] | tuple[int, ...]) -> np.ndarray:
    x, y, w, h = (int(v) for v in roi)
    if frame.shape[0] < y + h or frame.shape[1] < x + w:
        raise ValueError(
            f"camera frame {frame.shape[1]}x{frame.shape[0]} is smaller than the calibrated "
            f"ROI {list(roi)}: recalibrate with `vasctk robot calibrate` for this camera"
        )
    return frame[y : y + h, x : x + w]


def vessel_mask(reference: np.ndarray, seg: SegmentationConfig) -> np.ndarray:
    """Vessel pixels of a reference frame (BGR, ROI): saturated (dyed) and cleaned."""
    hsv = cv2.cvtColor(reference, cv2.COLOR_BGR2HSV)
    mask: np.ndarray = (hsv[..., 1] > seg.vessel_min_saturation).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _disk(max(1, seg.open_px)))
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _disk(max(1, seg.close_px)))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return mask.astype(bool)
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))  # the plate's one vessel tree
    return labels == largest


def wire_mask(
    frame: np.ndarray, reference: np.ndarray, seg: SegmentationConfig, lumen: np.ndarray
) -> np.ndarray:
    """Wire pixels of a frame (BGR, ROI), restricted to the (slightly dilated) lumen."""
    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY).astype(np.float32)
    if seg.mode == "difference":
        ref = cv2.cvtColor(reference, cv2.COLOR_BGR2GRAY).astype(np.float32)
        # lighting drifts between frames: match the frame's brightness to the reference
        gray *= float(np.median(ref)) / max(float(np.median(gray)), 1.0)
        raw = (ref - gray) > seg.wire_threshold
    elif seg.mode == "threshold":
        raw = gray < seg.wire_threshold
    else:
        raise ValueError(f"segmentation.mode='{seg.mode}' is unknown: use difference or threshold")
    inside = cv2.dilate(lumen.astype(np.uint8), _disk(2)).astype(bool)
    mask = (raw & inside).astype(np.uint8)
    if seg.open_px > 0:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, _disk(seg.open_px))
    if seg.close_px > 0:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _disk(seg.close_px))
    return mask.astype(bool)


def find_tip(
    mask: np.ndarray, outset_px: np.ndarray, min_pixels: int = 15, back_px: float = 8.0
) -> WireDetection:
    """The tip: the wire pixel farthest along the wire from the outset end.

    Geodesic (8-connected, in-mask) distances from the wire pixel nearest the outset; the
    connected piece containing that pixel is the wire (specks elsewhere are ignored). The
    direction points from the centerline ``back_px`` behind the tip to the tip.
    """
    rows, cols = np.nonzero(mask)
    if len(rows) < min_pixels:
        return WireDetection(mask, None, None)
    index = -np.ones(mask.shape, np.int64)
    index[rows, cols] = np.arange(len(rows))
    src, dst, w = [], [], []
    h, wd = mask.shape
    for dr, dc, cost in ((0, 1, 1.0), (1, 0, 1.0), (1, 1, np.sqrt(2)), (1, -1, np.sqrt(2))):
        r2, c2 = rows + dr, cols + dc
        ok = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < wd)
        ok[ok] = index[r2[ok], c2[ok]] >= 0
        src.append(index[rows[ok], cols[ok]])
        dst.append(index[r2[ok], c2[ok]])
        w.append(np.full(int(ok.sum()), cost))
    n = len(rows)
    graph = coo_matrix(
        (np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)
    ).tocsr()
    pts = np.stack([cols, rows], axis=1).astype(np.float64)
    start = int(np.argmin(np.linalg.norm(pts - np.asarray(outset_px, np.float64), axis=1)))
    dist = dijkstra(graph, directed=False, indices=start)
    reach = np.isfinite(dist)
    if reach.sum() < min_pixels:
        return WireDetection(mask, None, None)
    far = float(dist[reach].max())
    tip_zone = reach & (dist >= far - 1.5)
    tip = pts[tip_zone].mean(axis=0)
    behind = reach & (np.abs(dist - (far - back_px)) <= 1.5)
    direction = None
    if behind.any():
        d = tip - pts[behind].mean(axis=0)
        if np.linalg.norm(d) > 1e-6:
            direction = d / np.linalg.norm(d)
    # centerline: mean pixel position per 3-px band of geodesic distance, outset → tip
    bands = np.floor(dist[reach] / 3.0).astype(int)
    reached = pts[reach]
    centerline = np.array([reached[bands == b].mean(axis=0) for b in np.unique(bands)])
    return WireDetection(mask, tip, direction, centerline)
