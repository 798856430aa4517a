"""Seeded procedural planar vessel trees and the named train / val / test anatomy sets."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tree import Branch, PhantomError, VesselTree

# Named sets in the spirit of the thesis: 4 training anatomies, 2 for validation (checkpoint
# selection), unseen ones for testing. Seeds are disjoint, so the test set is never trained on.
ANATOMY_SETS: dict[str, list[int]] = {
    "train": [0, 1, 2, 3],
    "val": [100, 101],
    "test": [200, 201, 202, 203, 204],
}


@dataclass
class GeneratorParams:
    """Knobs of the generator; lengths in mm."""

    n_bifurcations: int = 4
    tortuosity: float = 0.5  # 0 = straight vessels, 1 = strongly winding
    radius_min: float = 1.5
    radius_max: float = 2.5
    plate_size: tuple[float, float] = (150.0, 150.0)
    step: float = 2.0
    margin: float = 6.0  # clearance from the plate edge for closed branch ends
    n_targets: int = 3


class _Grower:
    def __init__(self, params: GeneratorParams, rng: np.random.Generator) -> None:
        self.p = params
        self.rng = rng
        self.occupied: list[tuple[np.ndarray, float, int]] = []  # (point, radius, branch)

    def clear(self, pt: np.ndarray, r: float, branch: int, ignore: set[int]) -> bool:
        for q, rq, b in self.occupied:
            if b in ignore:
                continue
            if np.hypot(*(pt - q)) < r + rq + 2.5:
                return False
        return True

    def inside(self, pt: np.ndarray) -> bool:
        w, h = self.p.plate_size
        return 0.0 <= pt[0] <= w and 0.0 <= pt[1] <= h

    def grow(
        self,
        start: np.ndarray,
        heading: float,
        radius: float,
        max_len: float,
        branch: int,
        ignore: set[int],
    ) -> tuple[np.ndarray, bool]:
        """Random-walk a centerline; returns points and whether it left the plate (open end).

        Curvature is a smoothed random process scaled by tortuosity; the heading drifts back to
        the initial one so vessels wind rather than curl up. Points are registered as they grow,
        so a branch avoids itself as well as the others.
        """
        pts = [start.copy()]
        h0 = heading
        curvature = 0.0
        k = 0.03 * self.p.tortuosity
        length = 0.0
        exited = False
        own_skip = int(np.ceil(4 * radius / self.p.step)) + 2
        while length < max_len:
            curvature = 0.8 * curvature + self.rng.normal(0.0, k)
            curvature = float(np.clip(curvature, -0.06, 0.06))
            heading += curvature * self.p.step + 0.04 * (h0 - heading)
            nxt = pts[-1] + self.p.step * np.array([np.cos(heading), np.sin(heading)])
            if not self.inside(nxt):
                pts.append(nxt)
                exited = True
                break
            if length > radius * 4 and not self.clear(nxt, radius, branch, ignore):
                break
            if len(pts) > own_skip and not all(
                np.hypot(*(nxt - q)) >= 2 * radius + 2.5 for q in pts[:-own_skip]
            ):
                break
            pts.append(nxt)
            length += self.p.step
        return np.array(pts), exited


def generate(seed: int, params: GeneratorParams | None = None) -> VesselTree:
    """A distinct planar vessel tree for each ``seed``; the same seed gives the same tree."""
    p = params or GeneratorParams()
    if p.n_bifurcations < 1:
        raise PhantomError("procedural phantom: n_bifurcations must be at least 1")
    if not 0.5 <= p.radius_min <= p.radius_max:
        raise PhantomError("procedural phantom: need 0.5 <= radius_min <= radius_max (mm)")
    rng = np.random.default_rng(seed)
    w, h = p.plate_size
    for _attempt in range(50):
        g = _Grower(p, rng)
        x0 = rng.uniform(0.3 * w, 0.7 * w)
        r_trunk = rng.uniform(0.8 * p.radius_max, p.radius_max)
        trunk, _ = g.grow(
            np.array([x0, 0.0]), np.pi / 2 + rng.normal(0, 0.15), r_trunk, 1.4 * h, 0, set()
        )
        if len(trunk) < 0.5 * h / p.step:
            continue
        branches = [Branch(trunk, r_trunk, None)]
        for q in trunk:
            g.occupied.append((q, r_trunk, 0))
        tries = 0
        while len(branches) - 1 < p.n_bifurcations and tries < 200:
            tries += 1
            parent = int(rng.integers(len(branches)))
            pb = branches[parent]
            n = len(pb.points)
            if n < 12:
                continue
            j = int(rng.integers(5, n - 5))
            d = pb.points[j + 1] - pb.points[j - 1]
            side = rng.choice([-1.0, 1.0])
            heading = np.arctan2(d[1], d[0]) + side * rng.uniform(np.radians(35), np.radians(70))
            r = float(np.clip(pb.radius[j] * rng.uniform(0.75, 0.9), p.radius_min, p.radius_max))
            start = pb.points[j].copy()
            idx = len(branches)
            pts, exited = g.grow(start, heading, r, rng.uniform(40, 90), idx, {parent})
            if len(pts) < 12:
                continue
            if not exited:
                # closed ends must keep clear of the plate edge
                end = pts[-1]
                if min(end[0], end[1], w - end[0], h - end[1]) < p.margin:
                    continue
            branches.append(Branch(pts, r, parent))
            for q in pts:
                g.occupied.append((q, r, idx))
        if len(branches) - 1 < p.n_bifurcations:
            continue
        targets = _pick_targets(branches, p, rng)
        if not targets:
            continue
        return VesselTree.from_branches(
            f"proc{seed}", branches, targets_mm=targets, plate_size=p.plate_size
        )
    raise PhantomError(
        f"procedural phantom seed {seed}: could not place {p.n_bifurcations} bifurcations on a "
        f"{w:.0f} x {h:.0f} mm plate; lower n_bifurcations or tortuosity"
    )


def _pick_targets(
    branches: list[Branch], p: GeneratorParams, rng: np.random.Generator
) -> list[tuple[float, float]]:
    """Targets near the far end of side branches, at least 5 mm inside the plate."""
    w, h = p.plate_size
    out = []
    for b in branches[1:]:
        pts = b.points
        inside = [
            k
            for k in range(len(pts))
            if min(pts[k, 0], pts[k, 1], w - pts[k, 0], h - pts[k, 1]) > 8.0
        ]
        if len(inside) < 6:
            continue
        k = inside[-3]
        out.append((float(pts[k, 0]), float(pts[k, 1])))
    rng.shuffle(out)
    return out[: p.n_targets]


def anatomy_set(name: str) -> list[str]:
    """Phantom names (``proc<seed>``) of a named set: train, val or test."""
    if name not in ANATOMY_SETS:
        raise PhantomError(
            f"unknown anatomy set '{name}': choose one of {', '.join(sorted(ANATOMY_SETS))}"
        )
    return [f"proc{s}" for s in ANATOMY_SETS[name]]
