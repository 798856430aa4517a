"""Vessel-tree model: centerline graph with a radius per point, outset and targets.

Coordinates are millimetres on the plate, origin at the bottom-left corner, x to the right and
y up. Images use the usual row/column convention, so the y axis is flipped when rasterising.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import cv2
import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

# The DSAC-AE paper's pixel: a 140-pixel image across the 15 cm plate.
PAPER_IMAGE_PX = 140
PAPER_PLATE_MM = 150.0
PAPER_PX_MM = PAPER_PLATE_MM / PAPER_IMAGE_PX


class PhantomError(ValueError):
    """A phantom definition or input file that cannot be used, with the reason and the fix."""


@dataclass(init=False)
class Branch:
    """One vessel segment: a centerline polyline with a radius at each point (mm).

    ``parent`` is the index of the branch it leaves from; its first point is joined to the nearest
    centerline point of the parent. ``None`` marks the root (the trunk at the outset).
    """

    points: np.ndarray
    radius: np.ndarray
    parent: int | None = None

    def __init__(
        self, points: ArrayLike, radius: ArrayLike | float, parent: int | None = None
    ) -> None:
        # one radius for every point, or one each
        self.points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        r = np.broadcast_to(np.asarray(radius, np.float64), (len(self.points),))
        self.radius = np.array(r)
        self.parent = parent


@dataclass
class CorrectPath:
    """Shortest route outset → target over the centerline graph (Dijkstra)."""

    nodes: np.ndarray  # node indices, outset first
    points: np.ndarray  # (n, 2) mm
    radius: np.ndarray  # (n,) mm
    arclength: np.ndarray  # (n,) mm from the outset

    @property
    def length(self) -> float:
        return float(self.arclength[-1])


def resample_polyline(
    points: np.ndarray, spacing: float | None = None, count: int | None = None
) -> np.ndarray:
    """Points along the polyline at (nearly) equal arclength ``spacing``, or exactly
    ``count`` evenly spaced points; end points kept."""
    points = np.asarray(points, dtype=np.float64)
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = count if count is not None else max(2, int(np.ceil(s[-1] / spacing)) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, points[:, 0]), np.interp(t, s, points[:, 1])], axis=1)


def catmull_rom(control: np.ndarray, samples_per_segment: int = 16) -> np.ndarray:
    """Smooth curve through ``control`` points (centripetal-free uniform Catmull-Rom)."""
    c = np.asarray(control, dtype=np.float64)
    if len(c) < 3:
        return c
    ext = np.vstack([2 * c[0] - c[1], c, 2 * c[-1] - c[-2]])
    t = np.linspace(0.0, 1.0, samples_per_segment, endpoint=False)[:, None]
    out = []
    for i in range(1, len(ext) - 2):
        p0, p1, p2, p3 = ext[i - 1], ext[i], ext[i + 1], ext[i + 2]
        out.append(
            0.5
            * (
                2 * p1
                + (-p0 + p2) * t
                + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2
                + (-p0 + 3 * p1 - 3 * p2 + p3) * t**3
            )
        )
    out.append(c[-1:])
    return np.vstack(out)


@dataclass
class VesselTree:
    """Centerline graph of a planar phantom.

    ``nodes`` are centerline points (mm) with ``radius`` each; ``edges`` join neighbouring points.
    ``outset`` is where the wire enters (a node index), ``outset_direction`` the unit vector into
    the vessel there; ``targets`` are node indices. ``plate_size`` is (width, height) in mm.
    """

    name: str
    nodes: np.ndarray
    radius: np.ndarray
    edges: np.ndarray
    outset: int
    targets: list[int]
    plate_size: tuple[float, float] = (PAPER_PLATE_MM, PAPER_PLATE_MM)
    depth: float = 3.0
    outset_direction: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0]))

    def __post_init__(self) -> None:
        self.nodes = np.asarray(self.nodes, dtype=np.float64)
        self.radius = np.asarray(self.radius, dtype=np.float64)
        self.edges = np.asarray(self.edges, dtype=np.int64).reshape(-1, 2)
        d = np.asarray(self.outset_direction, dtype=np.float64)
        self.outset_direction = d / np.linalg.norm(d)
        if len(self.nodes) < 2 or len(self.edges) == 0:
            raise PhantomError(f"phantom '{self.name}' has no vessels: add at least one branch")
        if not self.targets:
            raise PhantomError(f"phantom '{self.name}' has no target: give at least one")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_branches(
        cls,
        name: str,
        branches: list[Branch],
        targets_mm: list[tuple[float, float]],
        spacing: float = 0.5,
        plate_size: tuple[float, float] = (PAPER_PLATE_MM, PAPER_PLATE_MM),
        depth: float = 3.0,
        target_tolerance: float = 0.5,
    ) -> VesselTree:
        """Join branch polylines into one graph; the root branch's first point is the outset."""
        roots = [i for i, b in enumerate(branches) if b.parent is None]
        if not roots:
            raise PhantomError(f"phantom '{name}': no root branch (parent=None) marks the outset")
        nodes, radius, edges, offsets = [], [], [], []
        count = 0
        for b in branches:
            seg = np.linalg.norm(np.diff(b.points, axis=0), axis=1)
            s = np.concatenate([[0.0], np.cumsum(seg)])
            pts = resample_polyline(b.points, spacing)
            seg2 = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            s2 = np.concatenate([[0.0], np.cumsum(seg2)])
            r = np.interp(s2, s, b.radius)
            offsets.append(count)
            idx = np.arange(count, count + len(pts))
            edges.append(np.stack([idx[:-1], idx[1:]], axis=1))
            nodes.append(pts)
            radius.append(r)
            count += len(pts)
        for bi, b in enumerate(branches):
            if b.parent is None:
                continue
            if not 0 <= b.parent < len(branches) or b.parent == bi:
                raise PhantomError(f"phantom '{name}': branch {bi} has invalid parent {b.parent}")
            p0 = offsets[b.parent]
            parent_pts = nodes[b.parent]
            j = int(np.argmin(np.linalg.norm(parent_pts - nodes[bi][0], axis=1)))
            edges.append(np.array([[p0 + j, offsets[bi]]]))
        all_nodes = np.vstack(nodes)
        root = branches[roots[0]]
        direction = root.points[min(3, len(root.points) - 1)] - root.points[0]
        tree = cls(
            name=name,
            nodes=all_nodes,
            radius=np.concatenate(radius),
            edges=np.vstack(edges),
            outset=offsets[roots[0]],
            targets=[0],
            plate_size=plate_size,
            depth=depth,
            outset_direction=direction,
        )
        tree.targets = [tree.snap_target(t, target_tolerance) for t in targets_mm]
        return tree

    def snap_target(self, xy: tuple[float, float], tolerance: float = 0.5) -> int:
        """Node index of a target given in mm; it must lie inside a vessel lumen."""
        dist, i = self.kdtree.query(np.asarray(xy, dtype=np.float64))
        if dist > self.radius[i] + tolerance:
            raise PhantomError(
                f"phantom '{self.name}': target ({xy[0]:.1f}, {xy[1]:.1f}) mm lies outside every "
                f"vessel (nearest centerline point is {dist:.1f} mm away at "
                f"({self.nodes[i, 0]:.1f}, {self.nodes[i, 1]:.1f}) mm); place it inside a vessel"
            )
        return int(i)

    def beyond_the_lumen(self, pts: np.ndarray) -> float:
        """mm by which the point of ``pts`` furthest outside the lumen (the model's radius)
        lies beyond it; negative when all are inside. Points off the plate do not count, and
        behind the outset the introducer counts as lumen (as wide as the vessel at the
        outset): a wire's shaft lies in it, on the plate too where the outset is not on
        the plate's edge."""
        w, h = self.plate_size
        on_plate = (pts[:, 0] > 1) & (pts[:, 0] < w - 1) & (pts[:, 1] > 1) & (pts[:, 1] < h - 1)
        if not on_plate.any():
            return 0.0
        pts = pts[on_plate]
        d, i = self.kdtree.query(pts, k=min(8, len(self.nodes)))
        d, i = d.reshape(len(d), -1), i.reshape(len(i), -1)
        beyond = np.min(d - self.radius[i], axis=1)
        u = self.outset_direction
        rel = pts - self.nodes[self.outset]
        behind = rel @ u <= 0.0
        if behind.any():
            across = np.abs(rel[behind] @ np.array([-u[1], u[0]])) - self.radius[self.outset]
            beyond[behind] = np.minimum(beyond[behind], across)
        return float(np.max(beyond))

    # ------------------------------------------------------------------ graph queries
    @cached_property
    def kdtree(self) -> cKDTree:
        return cKDTree(self.nodes)

    @cached_property
    def _graph(self) -> csr_matrix:
        a, b = self.edges[:, 0], self.edges[:, 1]
        w = np.linalg.norm(self.nodes[a] - self.nodes[b], axis=1)
        w = np.maximum(w, 1e-9)  # csgraph reads an explicit 0 as "no edge"
        n = len(self.nodes)
        rows, cols = np.concatenate([a, b]), np.concatenate([b, a])
        return coo_matrix((np.concatenate([w, w]), (rows, cols)), shape=(n, n)).tocsr()

    def graph(self) -> csr_matrix:
        """Symmetric sparse adjacency matrix weighted by edge length (mm)."""
        return self._graph

    def n_components(self) -> int:
        return int(connected_components(self.graph(), directed=False)[0])

    def distances_from(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra distances (mm) and predecessors from ``node`` to every centerline point."""
        dist, pred = dijkstra(self.graph(), directed=False, indices=node, return_predecessors=True)
        return dist, pred

    def distance_to_target(self, target_index: int = 0) -> np.ndarray:
        """Dijkstra distance along the centerline from every point to the target (mm)."""
        return self.distances_from(self.targets[target_index])[0]

    def correct_path(self, target_index: int = 0) -> CorrectPath:
        """Shortest path outset → target; raises if the target cannot be reached."""
        if not 0 <= target_index < len(self.targets):
            raise PhantomError(
                f"phantom '{self.name}' has {len(self.targets)} target(s); "
                f"target index {target_index} does not exist (use 0..{len(self.targets) - 1})"
            )
        target = self.targets[target_index]
        dist, pred = self.distances_from(target)
        if not np.isfinite(dist[self.outset]):
            raise PhantomError(
                f"phantom '{self.name}': target {target_index} at "
                f"({self.nodes[target, 0]:.1f}, {self.nodes[target, 1]:.1f}) mm is not reachable "
                "from the outset along the vessels; connect its branch to the tree"
            )
        path = [self.outset]
        while path[-1] != target:
            path.append(int(pred[path[-1]]))
        nodes = np.asarray(path)
        pts = self.nodes[nodes]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        return CorrectPath(nodes=nodes, points=pts, radius=self.radius[nodes], arclength=s)

    def branch_points(self) -> np.ndarray:
        """Indices of bifurcation nodes (degree ≥ 3)."""
        deg = np.bincount(self.edges.ravel(), minlength=len(self.nodes))
        return np.flatnonzero(deg >= 3)

    # ------------------------------------------------------------------ rasterising
    def lumen_mask(self, width_px: int, height_px: int | None = None) -> np.ndarray:
        """Binary (uint8 0/1) image of the vessel lumen covering the whole plate."""
        height_px = height_px or int(round(width_px * self.plate_size[1] / self.plate_size[0]))
        sx = width_px / self.plate_size[0]
        sy = height_px / self.plate_size[1]
        # Draw at 4x and reduce, so thin vessels keep their width at low resolution.
        k = 4 if width_px < 600 else 1
        img: np.ndarray = np.zeros((height_px * k, width_px * k), np.uint8)
        shift = 4  # sub-pixel precision for cv2 drawing
        px = self.to_pixels(self.nodes, sx * k, sy * k, height_px * k)
        fp = np.round(px * (1 << shift)).astype(np.int32)
        for a, b in self.edges:
            r = 0.5 * (self.radius[a] + self.radius[b])
            t = max(1, int(round(2 * r * sx * k)))
            cv2.line(img, tuple(fp[a]), tuple(fp[b]), 1, t, cv2.LINE_8, shift)
        for i in range(len(self.nodes)):
            cv2.circle(
                img,
                tuple(fp[i]),
                int(round(self.radius[i] * sx * k * (1 << shift))),
                1,
                -1,
                cv2.LINE_8,
                shift,
            )
        if k > 1:
            img = cv2.resize(
                img.astype(np.float32), (width_px, height_px), interpolation=cv2.INTER_AREA
            )
            img = (img >= 0.5).astype(np.uint8)
        return img

    def to_pixels(self, xy_mm: np.ndarray, sx: float, sy: float, height_px: int) -> np.ndarray:
        """Plate mm → image (column, row) with row 0 at the top edge of the plate."""
        xy_mm = np.asarray(xy_mm, dtype=np.float64)
        return np.stack([xy_mm[..., 0] * sx, height_px - xy_mm[..., 1] * sy], axis=-1)
