"""Collision geometry of a phantom: vertical walls along the lumen outline, plus the introducer.

The outline comes from a fine raster of the lumen, so a phantom from any source (built-in,
generated, loaded from a mask) gets walls the same way. Vessel ends on the plate edge are left
open by extending them past the edge: a wire can leave the model there, as on the real plate.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import TYPE_CHECKING

import cv2
import numpy as np

if TYPE_CHECKING:
    from ..phantoms.tree import VesselTree


EXTENSION_MM = 15.0
# Outline simplification (raster px of 0.2 mm): walls deviate < 0.2 mm from the lumen edge,
# and a long straight wall is one segment, which keeps the slab count (and step cost) low.
OUTLINE_TOLERANCE_PX = 1.0
# Longest piece of a wall segment whose slab is limited by a lumen close behind it
SPLIT_MM = 1.5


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
        pieces += _wedge_cores(poly, inside)
        poly, n, depth = _split_where_thin(poly, inside, thickness)
        d = np.roll(poly, -1, axis=0) - poly  # segment i runs from poly[i] to poly[i + 1]
        u = d / np.linalg.norm(d, axis=1, keepdims=True)
        # mitre at vertex k, between segment k - 1 and segment k, as deep as the thinner one
        n_prev = np.roll(n, 1, axis=0)
        m = n + n_prev
        m /= np.linalg.norm(m, axis=1, keepdims=True) + 1e-12
        cos_half = np.clip(np.sum(m * n, axis=1), 1.0 / 3.0, 1.0)
        at_vertex = np.minimum(depth, np.roll(depth, 1))
        m *= (at_vertex / cos_half)[:, None]
        # between two pieces of one split segment each keeps its own depth (a step, no taper)
        straight = np.sum(n * n_prev, axis=1) > 1.0 - 1e-9
        own = depth[:, None] * n
        start = np.where(straight[:, None], own, m)
        end = np.where(np.roll(straight, -1)[:, None], own, np.roll(m, -1, axis=0))
        q = np.roll(poly, -1, axis=0)
        for k in range(len(poly)):
            pieces.append(np.array([poly[k], q[k], q[k] + end[k], poly[k] + start[k]]))
            # a convex lumen corner turns the normals apart; past ~110 degrees between them
            # the clipped mitre no longer closes the gap behind the vertex
            if np.dot(n[k], n_prev[k]) < -0.35 and _turns_outward(u[k - 1], u[k], n[k]):
                t = at_vertex[k]
                pieces.append(
                    np.array([poly[k], poly[k] + t * n_prev[k], poly[k] + m[k], poly[k] + t * n[k]])
                )
    return pieces


def _wedge_cores(
    poly: np.ndarray,
    inside: Callable[[np.ndarray], bool],
    reach: tuple[float, ...] = (12.0, 8.0, 5.0, 3.0, 2.0),
) -> list[np.ndarray]:
    """A solid triangle inside each wedge of wall that points into the lumen (the inside of a
    sharp bend, a carina): apex at the wedge's tip, its other corners on the outline
    ``reach`` mm before and after it, the longest reach whose triangle holds no lumen. The
    slabs on the wedge's two faces thin out towards its tip, where the solid between the
    lumens is thin, so the wedge's middle was hollow behind them, and a tip or shaft link
    pressed round the bend got through the thin slabs into it and ran free (6-10 mm beyond
    the lumen on sharp-cornered masks)."""
    closed = np.vstack([poly, poly[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = arc[-1]

    def at(s: float) -> np.ndarray:
        s %= total
        return np.array([np.interp(s, arc, closed[:, 0]), np.interp(s, arc, closed[:, 1])])

    turn = np.zeros(len(poly))
    for k in range(len(poly)):
        a, v, b = at(arc[k] - 2.0), poly[k], at(arc[k] + 2.0)
        u0, u1 = v - a, b - v
        n0, n1 = np.linalg.norm(u0), np.linalg.norm(u1)
        if n0 < 1e-6 or n1 < 1e-6:
            continue
        cos = float(np.dot(u0, u1) / (n0 * n1))
        mid = 0.5 * (a + b)
        # a wedge of wall: the chord between the neighbours runs through solid, not lumen
        if cos < np.cos(np.radians(50.0)) and not inside(mid):
            turn[k] = np.arccos(np.clip(cos, -1.0, 1.0))
    cores = []
    for k in np.flatnonzero(turn).tolist():
        near = np.abs((arc[:-1] - arc[k] + total / 2) % total - total / 2) < 2.0
        if turn[k] < turn[near].max():
            continue  # one core per wedge: at its sharpest vertex
        for r in reach:
            tri = np.array([poly[k], at(arc[k] - r), at(arc[k] + r)])
            if _holds_no_lumen(tri, inside):
                cores.append(tri)
                break
    return cores


def _holds_no_lumen(
    tri: np.ndarray, inside: Callable[[np.ndarray], bool], margin: float = 0.3
) -> bool:
    """True if no lumen lies inside the triangle once its edges are moved ``margin`` mm in
    (two of them run along the outline, which the raster places within a pixel)."""
    a, b, c = tri
    la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)
    perimeter = la + lb + lc
    incentre = (la * a + lb * b + lc * c) / perimeter
    ab, ac = b - a, c - a
    inradius = abs(ab[0] * ac[1] - ab[1] * ac[0]) / perimeter  # twice the area / perimeter
    if inradius <= margin:
        return False
    shrunk = incentre + (tri - incentre) * (1.0 - margin / inradius)
    for w0 in np.linspace(0.0, 1.0, 9):
        for w1 in np.linspace(0.0, 1.0 - w0, max(2, int(9 * (1.0 - w0)))):
            xy = w0 * shrunk[0] + w1 * shrunk[1] + (1.0 - w0 - w1) * shrunk[2]
            if inside(xy):
                return False
    return True


def _outward_normals(
    poly: np.ndarray, inside: Callable[[np.ndarray], bool]
) -> tuple[np.ndarray, np.ndarray]:
    """Drop zero-length segments; each remaining segment's unit normal out of the lumen."""
    d = np.roll(poly, -1, axis=0) - poly
    length = np.linalg.norm(d, axis=1)
    keep = length > 1e-6
    poly, d, length = poly[keep], d[keep], length[keep]
    u = d / length[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    # point every normal out of the lumen (the polylines' orientation is not known)
    for k in range(len(poly)):
        if inside(poly[k] + 0.5 * d[k] + 0.3 * n[k]):
            n[k] = -n[k]
    return poly, n


def _split_where_thin(
    poly: np.ndarray, inside: Callable[[np.ndarray], bool], cap: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The outline with every segment whose solid behind it is thinner than ``cap`` somewhere
    halved, and its halves again, down to SPLIT_MM, so that each piece's slab is as deep as
    the solid behind that piece: one depth for a whole long segment (its thinnest point,
    e.g. where it runs into the tip of the wedge between two legs of a zigzag) left the rest
    of the wedge hollow, and a link pushed through the thin slab ran free inside it (16 mm
    beyond the lumen on a sharp-cornered mask). Returns the vertices, outward normals and
    slab depths of the pieces."""
    poly, n = _outward_normals(poly, inside)
    d = np.roll(poly, -1, axis=0) - poly
    verts, normals, depths = [], [], []

    def add(a: np.ndarray, seg: np.ndarray, normal: np.ndarray) -> None:
        depth = _solid_depth(a, seg, normal, inside, cap)
        if depth < cap and np.linalg.norm(seg) > 2 * SPLIT_MM:
            add(a, seg / 2, normal)
            add(a + seg / 2, seg / 2, normal)
            return
        verts.append(a)
        normals.append(normal)
        depths.append(depth)

    for k in range(len(poly)):
        add(poly[k], d[k], n[k])
    # A corner's mitre is as deep as the thinner of its two slabs, so a deep slab beside a
    # thin one tapered over its whole length: cut SPLIT_MM off that end, to taper alone.
    v, nn, dep = np.array(verts), np.array(normals), np.array(depths)
    out_v, out_n, out_d = [], [], []
    for k in range(len(v)):
        a, seg = v[k], v[(k + 1) % len(v)] - v[k]
        length = float(np.linalg.norm(seg))
        u = seg / length
        thin_before = dep[k - 1] < dep[k] - 0.05 and nn[k - 1] @ nn[k] < 1.0 - 1e-9
        nxt = (k + 1) % len(v)
        thin_after = dep[nxt] < dep[k] - 0.05 and nn[nxt] @ nn[k] < 1.0 - 1e-9
        cuts = [0.0]
        if thin_before and length > 2 * SPLIT_MM:
            cuts.append(SPLIT_MM)
        if thin_after and length - cuts[-1] > 2 * SPLIT_MM:
            cuts.append(length - SPLIT_MM)
        cuts.append(length)
        uncut = len(cuts) == 2
        for t0, t1 in itertools.pairwise(cuts):
            start = a + t0 * u
            out_v.append(start)
            out_n.append(nn[k])
            out_d.append(
                dep[k] if uncut else _solid_depth(start, (t1 - t0) * u, nn[k], inside, cap)
            )
    return np.array(out_v), np.array(out_n), np.array(out_d)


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
