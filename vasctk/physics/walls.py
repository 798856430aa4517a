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
    """Solid convex pieces behind the outline, as the corners (xy) of their footprints.

    Zero-thickness triangles let a pushed wire slip through between two contact points, and
    a thin slab lets a wire pressed into the outside of a sharp bend through (measured on
    polyline masks: 1.5-5 mm beyond the lumen at 1 mm). So each outline segment gets a slab
    ``thickness`` deep, but never deeper than the solid wall behind it (where another lumen
    lies close behind, as at a carina, it stops short of it); neighbouring slabs meet on the
    bisector of their corner (mitred), and where a convex corner of the lumen is too sharp
    for a mitre, a wedge fills the gap between the two slabs.
    """
    pieces = []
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
        depth = np.array(
            [_solid_depth(poly[k], d[k], n[k], inside, thickness) for k in range(len(poly))]
        )
        # mitre at vertex k, between segment k - 1 and segment k, as deep as the thinner one
        n_prev = np.roll(n, 1, axis=0)
        m = n + n_prev
        m /= np.linalg.norm(m, axis=1, keepdims=True) + 1e-12
        cos_half = np.clip(np.sum(m * n, axis=1), 1.0 / 3.0, 1.0)
        at_vertex = np.minimum(depth, np.roll(depth, 1))
        m *= (at_vertex / cos_half)[:, None]
        m_next = np.roll(m, -1, axis=0)
        q = np.roll(poly, -1, axis=0)
        for k in range(len(poly)):
            pieces.append(np.array([poly[k], q[k], q[k] + m_next[k], poly[k] + m[k]]))
            # a convex lumen corner turns the normals apart; past ~110 degrees between them
            # the clipped mitre no longer closes the gap behind the vertex
            if np.dot(n[k], n_prev[k]) < -0.35 and _turns_outward(u[k - 1], u[k], n[k]):
                t = at_vertex[k]
                pieces.append(
                    np.array([poly[k], poly[k] + t * n_prev[k], poly[k] + m[k], poly[k] + t * n[k]])
                )
    return pieces


def _solid_depth(
    p: np.ndarray, d: np.ndarray, n: np.ndarray, inside: Callable[[np.ndarray], bool], cap: float
) -> float:
    """How deep solid material lies behind segment p → p + d along its outward normal n
    (at most ``cap``), sampled along it: a slab must not reach another lumen."""
    # The outline lies within OUTLINE_TOLERANCE_PX of the raster's edge: start beyond that,
    # or the lumen this segment bounds reads as the next one.
    step, start, margin = 0.1, 0.5, 0.15
    depth = cap
    for f in (0.0, 0.25, 0.5, 0.75, 1.0):
        x = p + f * d
        t = start
        while t < depth + margin:
            if inside(x + t * n):
                depth = min(depth, t - margin)
                break
            t += step
    return max(depth, start - margin)


def _turns_outward(u_prev: np.ndarray, u: np.ndarray, n: np.ndarray) -> bool:
    """True if the outline turns away from the outward normal at this vertex (a convex
    corner of the lumen: the slabs behind the two segments fan apart)."""
    return float(np.dot(u - u_prev, n)) < 0.0
