"""Built-in phantoms modelled on the DSAC-AE paper's 15 × 15 cm plate (its Fig. 1 and Fig. 8)."""

from __future__ import annotations

import numpy as np

from .tree import Branch, VesselTree, catmull_rom


def _branch(control: list[tuple[float, float]], r0: float, r1: float, parent: int | None) -> Branch:
    pts = catmull_rom(np.array(control, dtype=np.float64))
    return Branch(points=pts, radius=np.linspace(r0, r1, len(pts)), parent=parent)


def fig1() -> VesselTree:
    """A route through three bifurcations, like the paper's Fig. 1(c).

    The wire enters at the bottom edge; the target sits in a right-hand side branch, so the
    correct path passes a left turn-off, then takes the right turn-off and a further fork.
    """
    branches = [
        # 0: trunk, bottom edge → top edge (open at both plate edges)
        _branch(
            [(78, 0), (77, 18), (72, 38), (68, 58), (72, 80), (82, 102), (86, 126), (84, 150)],
            2.3,
            1.9,
            None,
        ),
        # 1: left turn-off, leaves the plate at the left edge
        _branch([(71, 42), (55, 52), (38, 56), (20, 66), (0, 72)], 1.9, 1.7, 0),
        # 2: right turn-off towards the target region
        _branch([(70, 72), (88, 70), (106, 64), (122, 68), (134, 80), (138, 96)], 1.9, 1.7, 0),
        # 3: fork from branch 2, heading down-right (a wrong branch next to the target's)
        _branch([(108, 64), (116, 50), (128, 40), (142, 30)], 1.7, 1.6, 2),
        # 4: fork from branch 1, heading up (closed end)
        _branch([(40, 56), (38, 76), (33, 96), (37, 116), (32, 132)], 1.7, 1.6, 1),
    ]
    return VesselTree.from_branches("fig1", branches, targets_mm=[(137, 92)])


def fig8() -> VesselTree:
    """A more tortuous tree with more branches, like the paper's Fig. 8 test phantom."""
    branches = [
        # 0: tortuous trunk
        _branch(
            [
                (40, 0),
                (44, 14),
                (34, 28),
                (46, 42),
                (36, 58),
                (50, 72),
                (42, 88),
                (56, 104),
                (48, 120),
                (60, 136),
                (58, 150),
            ],
            2.4,
            1.9,
            None,
        ),
        # 1: right loop-like turn-off, winding to the right edge
        _branch(
            [(42, 40), (58, 38), (70, 46), (84, 38), (98, 46), (112, 38), (128, 46), (150, 42)],
            2.0,
            1.7,
            0,
        ),
        # 2: upper right turn-off → target branch
        _branch(
            [(47, 90), (64, 92), (76, 84), (90, 94), (104, 86), (116, 96), (126, 110)], 2.0, 1.7, 0
        ),
        # 3: fork from 2 going down (wrong branch)
        _branch([(91, 93), (96, 78), (104, 68), (118, 64), (130, 70)], 1.7, 1.6, 2),
        # 4: fork from 2 going up (wrong branch)
        _branch([(106, 88), (104, 104), (96, 118), (100, 134), (94, 148)], 1.7, 1.6, 2),
        # 5: left turn-off from the trunk
        _branch([(36, 56), (22, 62), (16, 78), (6, 90)], 1.9, 1.7, 0),
        # 6: fork from branch 1 going down
        _branch([(84, 39), (88, 24), (100, 14), (112, 8)], 1.8, 1.6, 1),
    ]
    return VesselTree.from_branches("fig8", branches, targets_mm=[(124, 106)])


def straight() -> VesselTree:
    """A short, nearly straight vessel with the target 45 mm ahead: the easy case on which a
    learner must succeed quickly (the learning smoke test and a sanity check for new ideas).
    The vessel ends closed past the target, so the only failure modes are stalling,
    retracting out, and jamming against the end."""
    branches = [_branch([(75, 0), (76, 20), (78, 40), (78, 62)], 2.2, 2.0, None)]
    return VesselTree.from_branches("straight", branches, targets_mm=[(78, 48)])


BUILTIN = {"fig1": fig1, "fig8": fig8, "straight": straight}
