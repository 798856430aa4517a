"""Seeded anatomies of four kinds for generalisation studies: Y-fork trees, side branches off a
continuing vessel, arches with branches off the outer curve, and tortuous vessels with S-bends.

``anat<seed>`` is one anatomy; ``seed % 4`` picks its kind (so any run of consecutive seeds
holds as many of each), the rest of the seed its shape. Vessel radii are 1.25-3 mm, bends of
the tortuous kind go down to 5 mm radius on the centerline, side branches leave at 30-90
degrees (90: renal-like), every vessel ends closed on the plate, and each anatomy has 2-4
targets. Coordinates in mm, origin bottom-left, y up; the outset is on the bottom edge.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from functools import cache

import numpy as np

from .procedural import GeneratorParams, generate
from .tree import Branch, PhantomError, VesselTree

PLATE_MM = 150.0
EDGE_MM = 8.0  # closed ends and targets keep this clear of the plate edge
GAP_MM = 2.5  # wall to wall, between vessels that do not join
TARGET_FROM_END_MM = 5.0
TARGET_FROM_JUNCTION_MM = 12.0
STEP_MM = 0.5
KINDS = ("fork", "side", "arch", "tortuous")


class _Path:
    """A centerline drawn as straights and circular turns (heading in radians, 0 = +x)."""

    def __init__(self, start: tuple[float, float], heading: float) -> None:
        self.points = [np.asarray(start, dtype=np.float64)]
        self.heading = heading

    def straight(self, length: float) -> _Path:
        n = max(1, int(np.ceil(length / STEP_MM)))
        d = np.array([np.cos(self.heading), np.sin(self.heading)]) * (length / n)
        for _ in range(n):
            self.points.append(self.points[-1] + d)
        return self

    def turn(self, radius: float, angle: float) -> _Path:
        """Follow a circle of ``radius`` through ``angle`` (positive: to the left)."""
        n = max(2, int(np.ceil(radius * abs(angle) / STEP_MM)))
        da = angle / n
        chord = 2 * radius * np.sin(abs(da) / 2)
        for _ in range(n):
            mid = self.heading + da / 2
            self.points.append(self.points[-1] + chord * np.array([np.cos(mid), np.sin(mid)]))
            self.heading += da
        return self

    @property
    def array(self) -> np.ndarray:
        return np.array(self.points)


def _arclength(points: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def _at(points: np.ndarray, s: float) -> tuple[np.ndarray, float]:
    """The point at arclength ``s`` and the heading there."""
    arc = _arclength(points)
    k = int(np.clip(np.searchsorted(arc, s), 1, len(points) - 1))
    d = points[k] - points[k - 1]
    return points[k].copy(), float(np.arctan2(d[1], d[0]))


def _on_plate(branch: Branch) -> bool:
    """Inside the plate, ``EDGE_MM`` clear of its edges (the root from 2 * EDGE_MM on: it
    starts at the outset, on the bottom edge)."""
    pts = branch.points
    if branch.parent is None:
        pts = pts[_arclength(pts) > 2 * EDGE_MM]
    lo, hi = EDGE_MM, PLATE_MM - EDGE_MM
    return bool(((pts >= lo) & (pts <= hi)).all())


def _clear(branches: list[Branch]) -> bool:
    """No vessel comes within ``GAP_MM`` (wall to wall) of another, or of itself further
    along, except where a branch leaves its parent."""
    junctions = [b.points[0] for b in branches if b.parent is not None]
    for i, b in enumerate(branches):
        s = _arclength(b.points)
        d = np.linalg.norm(b.points[:, None] - b.points[None], axis=2)
        far = np.abs(s[:, None] - s[None]) > np.pi * (b.radius.max() + GAP_MM) + 2.0
        if (d[far] < 2 * b.radius.max() + GAP_MM).any():
            return False
        for c in branches[i + 1 :]:
            d = np.linalg.norm(b.points[:, None] - c.points[None], axis=2)
            reach = b.radius.max() + c.radius.max() + GAP_MM
            near_junction = np.zeros_like(d, dtype=bool)
            for j in junctions:
                zone = 3 * reach + 4.0
                near_junction |= (np.linalg.norm(b.points - j, axis=1) < zone)[:, None] & (
                    np.linalg.norm(c.points - j, axis=1) < zone
                )[None]
            if (d[~near_junction] < reach).any():
                return False
    return True


def _closed(tree: VesselTree) -> bool:
    """Every vessel end but the outset lies ``EDGE_MM`` inside the plate."""
    degree = np.bincount(tree.edges.ravel(), minlength=len(tree.nodes))
    ends = tree.nodes[[i for i in np.flatnonzero(degree == 1) if i != tree.outset]]
    return bool(((ends >= EDGE_MM) & (ends <= PLATE_MM - EDGE_MM)).all())


def _target(branches: list[Branch], i: int, fraction: float) -> tuple[float, float] | None:
    """A target on branch ``i`` at ``fraction`` of its length, clear of its end, of the plate
    edge and of every junction; None if no such point."""
    b = branches[i]
    arc = _arclength(b.points)
    s = min(fraction * arc[-1], arc[-1] - TARGET_FROM_END_MM)
    if s <= 0:
        return None
    pt, _ = _at(b.points, s)
    if not (EDGE_MM <= pt[0] <= PLATE_MM - EDGE_MM and EDGE_MM <= pt[1] <= PLATE_MM - EDGE_MM):
        return None
    for c in branches:
        if c.parent is not None and np.linalg.norm(c.points[0] - pt) < TARGET_FROM_JUNCTION_MM:
            return None
    return float(pt[0]), float(pt[1])


def _side(rng: np.random.Generator) -> tuple[list[Branch], list[tuple[int, float]]]:
    """A vessel running up the plate with 1-3 branches off it at 30-90 degrees."""
    r_trunk = rng.uniform(2.0, 3.0)
    trunk = _Path((rng.uniform(55, 95), 0.0), np.pi / 2 + rng.normal(0, 0.08))
    trunk.straight(rng.uniform(25, 40)).turn(rng.uniform(80, 160), rng.uniform(-0.35, 0.35))
    trunk.straight(rng.uniform(50, 80))
    pts = trunk.array
    branches = [Branch(pts, r_trunk, None)]
    length = _arclength(pts)[-1]
    places = np.arange(30.0, length - 20.0, 24.0)
    n = min(int(rng.integers(1, 4)), len(places))
    spots = np.sort(rng.choice(places, size=n, replace=False))
    for s in spots:
        start, heading = _at(pts, s)
        side = rng.choice([-1.0, 1.0])
        angle = np.radians(90.0 if rng.random() < 0.3 else rng.uniform(30, 90))
        path = _Path(tuple(start), heading + side * angle)
        path.straight(rng.uniform(8, 14)).turn(rng.uniform(40, 90), rng.uniform(-0.3, 0.3))
        path.straight(rng.uniform(12, 28))
        branches.append(Branch(path.array, rng.uniform(1.25, min(2.0, r_trunk - 0.3)), 0))
    targets = [(i, 0.85) for i in range(1, len(branches))] + [(0, 0.95)]
    return branches, targets


def _arch(rng: np.random.Generator) -> tuple[list[Branch], list[tuple[int, float]]]:
    """Up a trunk, over an arch and down: 2-3 branches leave the arch's outer curve."""
    r_trunk = rng.uniform(2.5, 3.0)
    bend = rng.choice([-1.0, 1.0])  # -1 curves right, +1 left
    radius = rng.uniform(18, 30)
    x0 = 75 - bend * radius + rng.uniform(-10, 10)
    trunk = _Path((x0, 0.0), np.pi / 2)
    up = rng.uniform(50, 75)
    sweep = np.radians(rng.uniform(150, 180))
    trunk.straight(up).turn(radius, bend * sweep).straight(rng.uniform(25, 50))
    pts = trunk.array
    branches = [Branch(pts, r_trunk, None)]
    n = int(rng.integers(2, 4))
    arc_len = radius * sweep
    for f in np.linspace(0.2, 0.75, n) + rng.uniform(-0.04, 0.04, n):
        start, heading = _at(pts, up + f * arc_len)
        outward = heading - bend * np.pi / 2
        # lean the branch towards the plate's top, as the arch's branches run up
        direction = outward + 0.5 * np.angle(np.exp(1j * (np.pi / 2 - outward)))
        path = _Path(tuple(start), direction).straight(rng.uniform(8, 12))
        path.turn(rng.uniform(30, 60), rng.uniform(-0.3, 0.3)).straight(rng.uniform(8, 22))
        branches.append(Branch(path.array, rng.uniform(1.25, 2.0), 0))
    targets = [(i, 0.85) for i in range(1, len(branches))] + [(0, 0.97)]
    return branches, targets


def _tortuous(rng: np.random.Generator) -> tuple[list[Branch], list[tuple[int, float]]]:
    """A vessel through 2-4 bends of 5-12 mm radius that alternate side (S-bends), maybe
    with one branch."""
    r = rng.uniform(1.5, 2.25)
    path = _Path((rng.uniform(50, 100), 0.0), np.pi / 2).straight(rng.uniform(20, 35))
    side = rng.choice([-1.0, 1.0])
    for _ in range(int(rng.integers(2, 5))):
        angle = np.radians(rng.uniform(40, 110))
        # keep heading within 100 degrees of up, so the vessel goes on up the plate
        if abs(path.heading + side * angle - np.pi / 2) > np.radians(100):
            side = -side
        path.turn(rng.uniform(5, 12), side * angle).straight(rng.uniform(5, 18))
        side = -side
    path.turn(rng.uniform(8, 14), np.pi / 2 - path.heading).straight(rng.uniform(10, 25))
    pts = path.array
    branches = [Branch(pts, r, None)]
    targets = [(0, 0.55), (0, 0.95)]
    if rng.random() < 0.5:
        length = _arclength(pts)[-1]
        start, heading = _at(pts, rng.uniform(0.3, 0.6) * length)
        b = _Path(tuple(start), heading + rng.choice([-1, 1]) * np.radians(rng.uniform(45, 90)))
        b.straight(rng.uniform(20, 35))
        branches.append(Branch(b.array, rng.uniform(1.25, r - 0.1), 0))
        targets.append((1, 0.85))
    return branches, targets


_BUILDERS: dict[str, Callable[[np.random.Generator], tuple[list[Branch], list]]] = {
    "side": _side,
    "arch": _arch,
    "tortuous": _tortuous,
}


def kind_of(seed: int) -> str:
    """The kind of anatomy ``anat<seed>`` is."""
    return KINDS[seed % len(KINDS)]


def generate_anatomy(seed: int) -> VesselTree:
    """The anatomy ``anat<seed>``: the same seed gives the same plate, on any machine."""
    return copy.deepcopy(_generate(seed))  # a copy: callers set depth and targets on it


@cache  # a Y-fork tree with closed ends can take a few hundred attempts (~2 s)
def _generate(seed: int) -> VesselTree:
    kind = kind_of(seed)
    name = f"anat{seed}"
    if kind == "fork":
        n_forks = 2 + (seed // len(KINDS)) % 2
        params = GeneratorParams(
            n_bifurcations=n_forks, radius_min=1.25, radius_max=3.0, margin=EDGE_MM
        )
        for k in range(400):  # the Y-fork grower lets daughters leave the plate: keep closed
            tree = generate(seed * 1000 + k, params)
            if _closed(tree):
                tree.name = name
                return tree
        raise PhantomError(f"anatomy {name} (fork): no tree with closed ends in 400 attempts")
    rng = np.random.default_rng([seed, 7])
    for _attempt in range(200):
        branches, wanted = _BUILDERS[kind](rng)
        if not all(_on_plate(b) for b in branches) or not _clear(branches):
            continue
        targets = [t for i, f in wanted if (t := _target(branches, i, f)) is not None]
        if len(targets) < 2:
            continue
        return VesselTree.from_branches(name, branches, targets_mm=targets)
    raise PhantomError(f"anatomy {name} ({kind}): no shape fitted the plate in 200 attempts")
