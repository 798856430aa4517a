"""Collision geometry of a phantom: vertical walls along the lumen outline, plus the introducer.

The outline comes from a fine raster of the lumen, so a phantom from any source (built-in,
generated, loaded from a mask) gets walls the same way. Vessel ends on the plate edge are left
open by extending them past the edge: a wire can leave the model there, as on the real plate.
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from ..phantoms.tree import VesselTree

EXTENSION_MM = 15.0
# Outline simplification (raster px of 0.2 mm): walls deviate < 0.2 mm from the lumen edge,
# and a long straight wall is one segment, which keeps the slab count (and step cost) low.
OUTLINE_TOLERANCE_PX = 1.0


def open_ends(tree: VesselTree, tolerance: float = 1.0) -> list[tuple[int, np.ndarray]]:
    """Degree-1 nodes on the plate edge (other than the outset), with their outward direction."""
    deg = np.bincount(tree.edges.ravel(), minlength=len(tree.nodes))
    w, h = tree.plate_size
    out = []
    for i in np.flatnonzero(deg == 1):
        if i == tree.outset:
            continue
        x, y = tree.nodes[i]
        if min(x, y, w - x, h - y) > tolerance + tree.radius[i]:
            continue
        d = np.linalg.norm(tree.nodes - tree.nodes[i], axis=1)
        near = (d > 1.0) & (d < 4.0)
        inward = tree.nodes[near].mean(axis=0) - tree.nodes[i] if near.any() else -tree.nodes[i]
        out.append((int(i), -inward / (np.linalg.norm(inward) + 1e-12)))
    return out


def wall_outline(
    tree: VesselTree, introducer_length: float, introducer_half_width: float, res_mm: float = 0.2
) -> tuple[list[np.ndarray], Callable[[np.ndarray], bool]]:
    """Closed wall polylines (mm) around the lumen, the introducer and the open-end extensions.

    Returns the polylines and a look-up ``inside(xy) -> bool`` on the raster they came from.
    """
    w, h = tree.plate_size
    pad = max(introducer_length, EXTENSION_MM) + 5.0
    width_px = int(np.ceil((w + 2 * pad) / res_mm))
    height_px = int(np.ceil((h + 2 * pad) / res_mm))
    s = 1.0 / res_mm
    img = np.zeros((height_px, width_px), np.uint8)
    shift = 3

    def px(p: np.ndarray) -> tuple[int, int]:
        c = (p[0] + pad) * s
        r = (h + pad - p[1]) * s
        return int(round(c * (1 << shift))), int(round(r * (1 << shift)))

    for a, b in tree.edges:
        r = 0.5 * (tree.radius[a] + tree.radius[b])
        cv2.line(
            img,
            px(tree.nodes[a]),
            px(tree.nodes[b]),
            255,
            max(1, round(2 * r * s)),
            cv2.LINE_8,
            shift,
        )
    for i in range(len(tree.nodes)):
        cv2.circle(
            img,
            px(tree.nodes[i]),
            round(tree.radius[i] * s * (1 << shift)),
            255,
            -1,
            cv2.LINE_8,
            shift,
        )
    for i, d in open_ends(tree):
        r = tree.radius[i]
        cv2.line(
            img,
            px(tree.nodes[i]),
            px(tree.nodes[i] + EXTENSION_MM * d),
            255,
            max(1, round(2 * r * s)),
            cv2.LINE_8,
            shift,
        )
    o = tree.nodes[tree.outset]
    u = tree.outset_direction
    n = np.array([-u[1], u[0]])
    hw = introducer_half_width
    # the introducer overlaps 2 mm with the vessel so the join has no lip
    corners = [
        o + 2 * u + hw * n,
        o + 2 * u - hw * n,
        o - introducer_length * u - hw * n,
        o - introducer_length * u + hw * n,
    ]
    cv2.fillPoly(img, [np.array([px(c) for c in corners], np.int32)], 255, cv2.LINE_8, shift)
    contours, _ = cv2.findContours(img, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    polylines = []
    for c in contours:
        c = cv2.approxPolyDP(c, OUTLINE_TOLERANCE_PX, True).reshape(-1, 2).astype(np.float64)
        if len(c) < 3:
            continue
        xy = np.stack([c[:, 0] / s - pad, h + pad - c[:, 1] / s], axis=1)
        polylines.append(xy)

    def inside(xy: np.ndarray) -> bool:
        c = int(round((xy[0] + pad) * s))
        r = int(round((h + pad - xy[1]) * s))
        return 0 <= r < height_px and 0 <= c < width_px and bool(img[r, c])

    return polylines, inside


def wall_mesh(polylines: list[np.ndarray], height: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertical quads (two triangles each) standing on every outline segment, z ∈ [0, height]."""
    verts, tris = [], []
    count = 0
    for poly in polylines:
        nxt = np.roll(poly, -1, axis=0)
        for p, q in zip(poly, nxt, strict=True):
            verts.extend(
                [(p[0], p[1], 0.0), (q[0], q[1], 0.0), (q[0], q[1], height), (p[0], p[1], height)]
            )
            tris.extend([(count, count + 1, count + 2), (count, count + 2, count + 3)])
            count += 4
    return np.asarray(verts, np.float64), np.asarray(tris, np.int64)


def wall_slabs(
    polylines: list[np.ndarray], inside: Callable[[np.ndarray], bool], thickness: float
) -> list[np.ndarray]:
    """A solid slab behind every outline segment, as the 4 corners (xy) of its footprint.

    Zero-thickness triangles let a pushed wire slip through between two contact points; a
    slab ``thickness`` deep behind the wall surface does not. Neighbouring slabs meet on the
    bisector of their corner (mitred), so the wall has no seam to slip into at a corner.
    """
    slabs = []
    for poly in polylines:
        d = np.roll(poly, -1, axis=0) - poly  # segment i runs from poly[i] to poly[i + 1]
        length = np.linalg.norm(d, axis=1)
        keep = length > 1e-6
        poly, d, length = poly[keep], d[keep], length[keep]
        u = d / length[:, None]
        n = np.stack([-u[:, 1], u[:, 0]], axis=1)
        # point every normal out of the lumen (the polylines' orientation is not known)
        for k in range(len(poly)):
            if inside(poly[k] + 0.5 * d[k] + 0.3 * n[k]):
                n[k] = -n[k]
        # mitre at vertex k, between segment k - 1 and segment k
        m = n + np.roll(n, 1, axis=0)
        m /= np.linalg.norm(m, axis=1, keepdims=True) + 1e-12
        cos_half = np.clip(np.sum(m * n, axis=1), 1.0 / 3.0, 1.0)
        m *= (thickness / cos_half)[:, None]
        m_next = np.roll(m, -1, axis=0)
        q = np.roll(poly, -1, axis=0)
        for k in range(len(poly)):
            slabs.append(np.array([poly[k], q[k], q[k] + m_next[k], poly[k] + m[k]]))
    return slabs
