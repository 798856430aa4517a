"""Phantoms from a binary vessel-mask image (a segmentation or a photo of your own plate).

Skeleton → centerline graph, radius from the distance transform, outset and targets in pixel
coordinates (column, row; row 0 at the top of the image).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from skimage.morphology import skeletonize

from .tree import PhantomError, VesselTree

# A terminal skeleton branch shorter than this many radii of the vessel it leaves is a spur.
SPUR_FACTOR = 2.5
_NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def read_mask(path: str | Path) -> np.ndarray:
    """Binary mask (bool) from a PNG/JPEG; vessels are the bright pixels.

    8- or 16-bit, grey or colour, 0/255 or 0/1: a pixel is vessel above half the image's
    brightest value. An image whose colour is uniform and whose alpha channel carries the
    shape (a drawing exported with transparency) is read from its alpha channel.
    """
    path = Path(path)
    if not path.is_file():
        raise PhantomError(f"phantom mask '{path}' does not exist; give the path to a PNG file")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise PhantomError(f"phantom mask '{path}' is not a readable image; save it as PNG")
    if img.ndim == 3:
        colour, alpha = img[..., :3], img[..., 3] if img.shape[2] == 4 else None
        if alpha is not None and np.ptp(colour) == 0 and np.ptp(alpha) > 0:
            img = alpha  # the shape is only in the transparency
        else:
            img = colour.astype(np.float64).mean(axis=2)
    img = img.astype(np.float64)
    top = float(img.max())
    mask = img > top / 2 if top > 0 else np.zeros(img.shape, bool)
    _check_threshold(img, mask, path)
    return mask


def _check_threshold(img: np.ndarray, mask: np.ndarray, path: Path) -> None:
    """Refuse a mask whose brightest pixels are a few specks (a marker, noise, a scale bar)
    above dimmer vessels: half the brightest value would keep the specks and drop the
    vessels, and the plate would read as vessels too thin for a centerline."""
    dim = int(((img > 0) & ~mask).sum())
    kept = int(mask.sum())
    if kept < 100 and dim >= 10 * max(kept, 1):
        raise PhantomError(
            f"phantom mask '{path}': only {kept} pixels are brighter than half its brightest "
            f"value ({img.max():g}) while {dim} dimmer pixels are not black: a few bright "
            "pixels (a marker, noise, a scale bar) outshine the vessels. Draw the vessels in "
            "one bright value on black, or erase the bright specks"
        )


def _check_polarity(mask: np.ndarray, label: str) -> None:
    """Refuse a mask whose "vessel" is the background: white everywhere, or white touching
    all four borders and covering most of the plate (black vessels on white)."""
    if mask.all():
        raise PhantomError(
            f"phantom mask '{label}' is white everywhere: no vessel outline; vessels must be "
            "white on a black background"
        )
    borders = (mask[0].any(), mask[-1].any(), mask[:, 0].any(), mask[:, -1].any())
    if all(borders) and mask.mean() > 0.5:
        raise PhantomError(
            f"phantom mask '{label}' looks inverted: its white region covers "
            f"{100 * mask.mean():.0f} % of the image and touches every border; vessels must be "
            "white on black (invert the image, e.g. with OpenCV's bitwise_not)"
        )


def from_mask(
    mask: np.ndarray | str | Path,
    outset_px: tuple[float, float],
    targets_px: list[tuple[float, float]],
    plate_width_mm: float = 150.0,
    name: str | None = None,
    depth: float = 3.0,
    smoothing_iterations: int = 20,
) -> VesselTree:
    """Build a [`VesselTree`][vasctk.phantoms.tree.VesselTree] from a vessel mask; the image spans
    ``plate_width_mm``."""
    label = str(mask) if not isinstance(mask, np.ndarray) else (name or "mask")
    if not isinstance(mask, np.ndarray):
        mask = read_mask(mask)
    mask = np.asarray(mask).astype(bool)
    if mask.ndim != 2:
        raise PhantomError(f"phantom mask '{label}' must be a single-channel image")
    if not mask.any():
        raise PhantomError(
            f"phantom mask '{label}' is empty: no vessel pixels (vessels must be white on black)"
        )
    _check_polarity(mask, label)
    n_lab, _, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    big = [i for i in range(1, n_lab) if stats[i, cv2.CC_STAT_AREA] >= 20]
    if len(big) > 1:
        raise PhantomError(
            f"phantom mask '{label}' is disconnected: {len(big)} separate vessel regions; a wire "
            "can only reach one of them, so join them or erase the extra ones"
        )
    h_px, w_px = mask.shape
    mm_per_px = plate_width_mm / w_px
    dist = cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 5)
    skel = skeletonize(mask)
    rows, cols = np.nonzero(skel)
    if len(rows) < 2:
        raise PhantomError(
            f"phantom mask '{label}': its {int(mask.sum())} vessel pixels make no centerline; "
            "draw vessels at least 3 pixels wide and longer than they are wide"
        )
    rows, cols, edges = skeleton_graph(skel, dist)
    # Skeleton pixels form a staircase; Laplacian smoothing of the chain points (ends and
    # junctions fixed) removes most of the ~8 % length excess a pixel chain has on diagonals.
    xy = np.stack([cols + 0.5, rows + 0.5], axis=1).astype(np.float64)
    n = len(xy)
    adj = coo_matrix(
        (
            np.ones(2 * len(edges)),
            (np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]]),
        ),
        shape=(n, n),
    )
    adj = adj.tocsr()
    deg = np.asarray(adj.sum(axis=1)).ravel()
    movable = deg == 2
    for _ in range(smoothing_iterations):
        avg = adj @ xy / np.maximum(deg, 1)[:, None]
        xy[movable] = 0.5 * xy[movable] + 0.5 * avg[movable]
    radius_px = dist[rows, cols]
    nodes_mm = np.stack([xy[:, 0] * mm_per_px, (h_px - xy[:, 1]) * mm_per_px], axis=1)

    def snap(pt_px: tuple[float, float], what: str) -> int:
        c, r = float(pt_px[0]), float(pt_px[1])
        # A point on the image edge (an outset at the plate border) rounds onto the last pixel.
        ri, ci = int(np.clip(round(r), 0, h_px - 1)), int(np.clip(round(c), 0, w_px - 1))
        inside_image = -1 <= r <= h_px + 1 and -1 <= c <= w_px + 1
        if not inside_image or not mask[ri, ci]:
            raise PhantomError(
                f"phantom mask '{label}': {what} at pixel ({c:.0f}, {r:.0f}) (column, row) lies "
                "outside every vessel; give a point on a white vessel pixel"
            )
        d2 = (cols - c) ** 2 + (rows - r) ** 2
        return int(np.argmin(d2))

    outset = snap(outset_px, "outset")
    targets = [snap(t, f"target {i}") for i, t in enumerate(targets_px)]
    for i, t in enumerate(targets):
        gap_mm = float(np.linalg.norm(nodes_mm[t] - nodes_mm[outset]))
        if gap_mm < 2.0:
            raise PhantomError(
                f"phantom mask '{label}': target {i} at pixel {tuple(targets_px[i])} is "
                f"{gap_mm:.1f} mm from the outset at {tuple(outset_px)}; put the target further "
                "along the vessel"
            )
    # Direction into the vessel at the outset: towards the centerline points 5 mm further in.
    d_out = np.linalg.norm(nodes_mm - nodes_mm[outset], axis=1)
    ahead = (d_out > 3.0) & (d_out < 6.0)
    direction = (nodes_mm[ahead].mean(axis=0) - nodes_mm[outset]) if ahead.any() else (0.0, 1.0)
    tree = VesselTree(
        name=name or Path(label).stem,
        nodes=nodes_mm,
        radius=np.maximum(radius_px * mm_per_px, 0.5 * mm_per_px),
        edges=edges,
        outset=outset,
        targets=targets,
        plate_size=(plate_width_mm, h_px * mm_per_px),
        depth=depth,
        outset_direction=np.asarray(direction, dtype=np.float64),
    )
    for i in range(len(targets)):
        tree.correct_path(i)  # raises a clear error if a target is unreachable
    return tree


def sharp_corner_mask(seed: int, size: int = 600) -> tuple[np.ndarray, tuple, tuple]:
    """A vessel traced as a zigzag polyline with sharp 60-100 degree corners (4.5 mm wide on a
    15 cm plate), as a hand-drawn mask would be: (mask, outset, target), in pixels. Tests and
    ``make bench`` (section ``reach``) use it for skeleton spurs and wall crossing."""
    rng = np.random.default_rng(seed)
    img = np.zeros((size, size), np.uint8)
    ys = np.linspace(size - 1, 60, 7)
    xs = [300] + [300 + (60 if i % 2 else -60) + int(rng.integers(-20, 20)) for i in range(1, 7)]
    cv2.polylines(img, [np.array(list(zip(xs, ys, strict=True)), np.int32)], False, 255, 18)
    return img, (300, size - 1), (xs[-1], int(ys[-1]) + 10)


def write_mask(tree: VesselTree, path: str | Path, width_px: int = 600) -> Path:
    """Render a phantom's lumen to a PNG (white vessels), e.g. to edit it and load it back."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), tree.lumen_mask(width_px) * 255)
    return path


def skeleton_graph(
    skel: np.ndarray, radius_px: np.ndarray, spur_factor: float = SPUR_FACTOR
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centerline graph of a one-pixel skeleton: (rows, cols, edges) of the kept pixels.

    Two artefacts of a pixel skeleton are removed, because a wire and the path tracker would
    read them as vessels: a diagonal link that shortcuts an L of two 4-neighbour links (it
    turns every staircase step into a three-way junction), and spurs, the short twigs that
    thinning grows into every convex corner of the outline (a terminal branch shorter than
    ``spur_factor`` times the radius where it joins). A real side branch is longer than
    that; one that short is a dimple in the wall, not a vessel a wire can enter.
    """
    keep = skel.astype(bool).copy()
    h_px, w_px = keep.shape
    for _ in range(4):  # pruning a spur can leave a shorter one behind it
        rows, cols = np.nonzero(keep)
        index = -np.ones(keep.shape, np.int64)
        index[rows, cols] = np.arange(len(rows))
        edges = _pixel_edges(rows, cols, index, h_px, w_px)
        spurs = _spur_pixels(edges, len(rows), radius_px[rows, cols], spur_factor)
        if not len(spurs):
            return rows, cols, edges
        keep[rows[spurs], cols[spurs]] = False
    rows, cols = np.nonzero(keep)
    index = -np.ones(keep.shape, np.int64)
    index[rows, cols] = np.arange(len(rows))
    return rows, cols, _pixel_edges(rows, cols, index, h_px, w_px)


def _pixel_edges(
    rows: np.ndarray, cols: np.ndarray, index: np.ndarray, h_px: int, w_px: int
) -> np.ndarray:
    def at(rr: np.ndarray, cc: np.ndarray) -> np.ndarray:
        ok = (rr >= 0) & (rr < h_px) & (cc >= 0) & (cc < w_px)
        out = np.full(len(rr), -1)
        out[ok] = index[rr[ok], cc[ok]]
        return out

    a_list, b_list = [], []
    for dr, dc in _NEIGHBOURS:
        nb = at(rows + dr, cols + dc)
        keep = nb > np.arange(len(rows))
        if dr and dc:  # a diagonal: drop it where an L through a 4-neighbour joins the pair
            keep &= (at(rows + dr, cols) < 0) & (at(rows, cols + dc) < 0)
        a_list.append(np.flatnonzero(keep))
        b_list.append(nb[keep])
    return np.stack([np.concatenate(a_list), np.concatenate(b_list)], axis=1)


def _spur_pixels(edges: np.ndarray, n: int, radius_px: np.ndarray, factor: float) -> np.ndarray:
    """Pixels of terminal branches shorter than ``factor`` × the radius at their junction."""
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for a, b in edges:
        neighbours[a].append(int(b))
        neighbours[b].append(int(a))
    degree = np.array([len(x) for x in neighbours])
    spurs: list[int] = []
    for end in np.flatnonzero(degree == 1):
        chain, prev, cur = [int(end)], -1, int(end)
        while degree[cur] <= 2:
            nxt = [x for x in neighbours[cur] if x != prev]
            if not nxt:  # an isolated chain (a vessel without junctions): not a spur
                chain = []
                break
            prev, cur = cur, nxt[0]
            if degree[cur] <= 2:
                chain.append(cur)
        if not chain or degree[cur] < 3:
            continue
        if len(chain) < factor * radius_px[cur]:  # ~1 px of length per twig pixel
            spurs.extend(chain)
    return np.asarray(spurs, np.int64)
