"""Seeded procedural planar vessel trees and the named train / val / test anatomy sets."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tree import Branch, PhantomError, VesselTree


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
        straight: float = 0.0,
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
            if length < straight:  # keep a fork's angle: no winding right after it
                curvature = 0.0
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


# Daughters leave a fork this far either side of the parent's heading: the range in which a
# bent tip picks its branch by rotation (wider, the wire slides past the opening).
FORK_HALF_ANGLE = (np.radians(25), np.radians(32))


def generate(seed: int, params: GeneratorParams | None = None) -> VesselTree:
    """A distinct planar vessel tree for each ``seed``; the same seed gives the same tree.

    The trunk grows up from the bottom edge; each bifurcation ends a vessel in a Y-shaped
    fork whose two daughters leave 25-40 degrees either side of it, as at most anatomical
    bifurcations, until ``n_bifurcations`` forks are placed. Vessels wind by a random walk.
    """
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
        trunk, exited = g.grow(
            np.array([x0, 0.0]),
            np.pi / 2 + rng.normal(0, 0.15),
            r_trunk,
            rng.uniform(0.2, 0.35) * h,
            0,
            set(),
        )
        if exited or len(trunk) < 8:
            continue
        branches = [Branch(trunk, r_trunk, None)]
        g.occupied += [(q, r_trunk, 0) for q in trunk]
        open_ends = [0]  # vessels that end inside the plate and may fork
        forks, tries = 0, 0
        while forks < p.n_bifurcations and open_ends and tries < 200:
            tries += 1
            parent = open_ends.pop(int(rng.integers(len(open_ends))))
            kids = _fork(g, branches, parent, rng)
            if kids is None:
                continue
            for pts, r, child_exited in kids:
                idx = len(branches)
                branches.append(Branch(pts, r, parent))
                g.occupied += [(q, r, idx) for q in pts]
                if not child_exited:
                    open_ends.append(idx)
            forks += 1
        if forks < p.n_bifurcations:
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


def _fork(
    g: _Grower, branches: list[Branch], parent: int, rng: np.random.Generator
) -> list[tuple[np.ndarray, float, bool]] | None:
    """Grow two daughters from the end of ``parent``, or None if they do not fit."""
    p, pb = g.p, branches[parent]
    w, h = p.plate_size
    end = pb.points[-1]
    d = pb.points[-1] - pb.points[-3]
    heading = float(np.arctan2(d[1], d[0]))
    r = float(np.clip(pb.radius[-1] * rng.uniform(0.85, 0.95), p.radius_min, p.radius_max))
    kids = []
    for side in (-1.0, 1.0):
        child = heading + side * rng.uniform(*FORK_HALF_ANGLE)
        # the sibling is grown first and shares the fork point: ignore it near the start
        pts, exited = g.grow(end.copy(), child, r, rng.uniform(30, 70), -1, {parent, -1}, 12.0)
        if len(pts) < 8:
            return None
        if not exited and min(pts[-1, 0], pts[-1, 1], w - pts[-1, 0], h - pts[-1, 1]) < p.margin:
            return None  # closed ends must keep clear of the plate edge
        kids.append((pts, r, exited))
    # the two daughters must not run into each other beyond the fork
    a, b = kids[0][0], kids[1][0]
    far_a, far_b = (
        a[np.linalg.norm(a - end, axis=1) > 4 * r],
        b[np.linalg.norm(b - end, axis=1) > 4 * r],
    )
    if len(far_a) and len(far_b):
        gap = np.min(np.linalg.norm(far_a[:, None] - far_b[None], axis=2))
        if gap < 2 * r + 2.5:
            return None
    return kids


def _pick_targets(
    branches: list[Branch], p: GeneratorParams, rng: np.random.Generator
) -> list[tuple[float, float]]:
    """Targets near the far end of terminal vessels, at least 8 mm inside the plate."""
    w, h = p.plate_size
    parents = {b.parent for b in branches}
    out = []
    for i, b in enumerate(branches):
        if i in parents:
            continue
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
