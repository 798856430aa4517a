"""Where the tip is relative to the correct path: the shared input of rewards and metrics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..config.schema import EnvConfig
from ..physics.backend import Telemetry
from .tree import PAPER_PX_MM, VesselTree, resample_polyline


@dataclass
class StepInfo:
    """Per-step facts about the tip, in mm unless the name says px (the paper's pixel)."""

    tip: np.ndarray
    on_path: bool
    in_model: bool
    reached_target: bool
    distance_to_target: float  # along the correct path from the tip's projection
    distance_to_target_px: float
    target_distance_euclid: float
    path_s: float  # arclength of the tip's projection on the correct path
    progress: float  # furthest path_s reached on the correct path ÷ path length
    deviation: float  # tip to its nearest correct-path point
    path_index: int
    force: float
    bend_energy: float
    # cosine between the tip's heading and the correct path's direction at path_index
    heading_alignment: float = 1.0
    lumen_radius: float = 2.0  # the correct path's radius at path_index
    tip_movement: float = 0.0  # set by the env: tip displacement since the last step
    rotation_change: float = 0.0  # set by the env: wire rotation since the last step (rad)

    def as_dict(self) -> dict[str, float]:
        return {
            "tip_x": float(self.tip[0]),
            "tip_y": float(self.tip[1]),
            "on_path": float(self.on_path),
            "in_model": float(self.in_model),
            "reached_target": float(self.reached_target),
            "distance_to_target": self.distance_to_target,
            "progress": self.progress,
            "deviation": self.deviation,
            "force": self.force,
            "bend_energy": self.bend_energy,
        }


class PathTracker:
    """Tip position → on-path / wrong-branch / out-of-model, distance to target, progress."""

    def __init__(
        self,
        tree: VesselTree,
        target_index: int = 0,
        target_radius_px: float = EnvConfig.target_radius_px,
        spacing: float = 0.5,
        lumen_tolerance: float = 1.0,
    ) -> None:
        self.tree = tree
        self.target_index = target_index
        self.path = tree.correct_path(target_index)
        self.target_xy = tree.nodes[tree.targets[target_index]]
        self.target_radius_mm = target_radius_px * PAPER_PX_MM
        self.node_distance = tree.distance_to_target(target_index)
        # dense copy of the correct path for projections and path-following features
        self.points = resample_polyline(self.path.points, spacing)
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self.s[-1])
        self.radius = np.interp(
            self.s, self.path.arclength * self.length / self.path.length, self.path.radius
        )
        d = np.gradient(self.points, axis=0)
        self.directions = d / np.linalg.norm(d, axis=1, keepdims=True)
        du = np.gradient(self.directions, axis=0)
        self.curvature = np.linalg.norm(du, axis=1) / spacing
        self.spacing = spacing
        self._path_tree = cKDTree(self.points)
        # A centerline point counts as "on the correct path" if it is on it or inside the
        # path's lumen (the junction zone), so the tip crossing a bifurcation does not flicker.
        dist, idx = self._path_tree.query(tree.nodes)
        self.on_path_node = dist <= self.radius[idx] + 0.25
        self.lumen_tolerance = lumen_tolerance

    def in_lumen(self, xy: np.ndarray) -> bool:
        d, i = self.tree.kdtree.query(xy)
        return bool(d <= self.tree.radius[i] + self.lumen_tolerance)

    def inside_plate(self, xy: np.ndarray) -> bool:
        w, h = self.tree.plate_size
        return bool(0.0 <= xy[0] <= w and 0.0 <= xy[1] <= h)

    def project(self, xy: np.ndarray) -> tuple[float, int]:
        """Distance from ``xy`` to the correct path and the index of its nearest point."""
        dev, k = self._path_tree.query(np.asarray(xy, dtype=np.float64))
        return float(dev), int(k)

    def query(self, tel: Telemetry, best_s: float) -> StepInfo:
        tip = np.asarray(tel.tip, dtype=np.float64)
        _, node = self.tree.kdtree.query(tip)
        dev, k = self.project(tip)
        on_path = bool(self.on_path_node[node])
        in_model = self.inside_plate(tip) and self.in_lumen(tip)
        path_s = float(self.s[k])
        remaining = self.length - path_s
        euclid = float(np.linalg.norm(tip - self.target_xy))
        best = max(best_s, path_s) if (on_path and in_model) else best_s
        return StepInfo(
            tip=tip,
            on_path=on_path and in_model,
            in_model=in_model,
            reached_target=euclid <= self.target_radius_mm,
            distance_to_target=remaining,
            distance_to_target_px=remaining / PAPER_PX_MM,
            target_distance_euclid=euclid,
            path_s=path_s,
            progress=best / self.length,
            deviation=float(dev),
            path_index=int(k),
            force=float(tel.force),
            bend_energy=bend_energy(tel),
            heading_alignment=float(np.dot(tel.tip_direction, self.directions[k])),
            lumen_radius=float(self.radius[k]),
        )


def bend_energy(tel: Telemetry) -> float:
    """Σψ² over the wire's joint angles (thesis Eq. 2.15); from the polyline if no angles."""
    if tel.bend_angles is not None:
        return float(np.sum(np.square(tel.bend_angles)))
    if tel.wire_points is None or len(tel.wire_points) < 3:
        return 0.0
    seg = np.diff(tel.wire_points, axis=0)
    seg = seg / (np.linalg.norm(seg, axis=1, keepdims=True) + 1e-12)
    cos = np.clip(np.sum(seg[1:] * seg[:-1], axis=1), -1.0, 1.0)
    return float(np.sum(np.arccos(cos) ** 2))
