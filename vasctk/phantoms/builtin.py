"""Built-in phantoms modelled on the DSAC-AE paper's 15 × 15 cm plate (its Fig. 1 and Fig. 8)."""

from __future__ import annotations

import numpy as np

from .tree import Branch, VesselTree, catmull_rom


def _branch(control: list[tuple[float, float]], r0: float, r1: float, parent: int | None) -> Branch:
    pts = catmull_rom(np.array(control, dtype=np.float64))
    return Branch(points=pts, radius=np.linspace(r0, r1, len(pts)), parent=parent)


def fig1() -> VesselTree:
    """A route through three bifurcations, like the paper's Fig. 1(c).

    The wire enters at the bottom edge. The correct path goes right, right, then left; the
    wrong branches leave the plate (left, top and right edges), where the wire can leave the
    model. Every fork is Y-shaped, daughters 25-40 degrees either side of the parent, which is
    the range in which a bent tip picks its branch by rotation (see ``docs/physics.md``).
    """
    branches = [
        # 0: trunk from the bottom edge to the first fork
        _branch([(78, 0), (77, 14), (76, 28), (76, 40)], 2.3, 2.2, None),
        # 1: left daughter (wrong), winds out through the left edge
        _branch([(76, 40), (69, 52), (58, 62), (42, 68), (22, 76), (0, 84)], 2.0, 1.8, 0),
        # 2: right daughter (route) to the second fork
        _branch([(76, 40), (81, 52), (87, 64), (92, 74)], 2.1, 2.0, 0),
        # 3: second fork, left daughter (wrong), up through the top edge
        _branch([(92, 74), (90, 90), (87, 108), (89, 128), (86, 150)], 1.9, 1.7, 2),
        # 4: second fork, right daughter (route) to the third fork
        _branch([(92, 74), (103, 80), (114, 86)], 2.0, 1.9, 2),
        # 5: third fork, right daughter (wrong), out through the right edge
        _branch([(114, 86), (126, 84), (138, 76), (150, 70)], 1.8, 1.7, 4),
        # 6: third fork, left daughter (route): the target branch, closed end
        _branch([(114, 86), (119, 98), (126, 110), (130, 124), (130, 134)], 1.8, 1.6, 4),
    ]
    return VesselTree.from_branches("fig1", branches, targets_mm=[(130, 120)])


def fig8() -> VesselTree:
    """A more tortuous tree with more forks, like the paper's Fig. 8 test phantom: five
    bifurcations, two of them on the correct path, winding vessels between them."""
    branches = [
        # 0: tortuous trunk to the first fork
        _branch([(40, 0), (43, 12), (39, 24), (43, 36), (40, 48)], 2.4, 2.2, None),
        # 1: first fork, left daughter (wrong): winds to the left edge
        _branch([(40, 48), (33, 60), (22, 66), (14, 78), (4, 84), (0, 86)], 2.0, 1.8, 0),
        # 2: first fork, right daughter (route), tortuous
        _branch([(40, 48), (47, 59), (51, 70), (57, 80), (61, 91), (66, 100)], 2.1, 2.0, 0),
        # 3: fork off the wrong branch 1 (both daughters wrong), closed
        _branch([(22, 66), (20, 80), (25, 94), (20, 108)], 1.7, 1.6, 1),
        # 4: second fork, left daughter (wrong): up and out of the top edge
        _branch([(66, 100), (64, 114), (70, 126), (66, 138), (70, 150)], 1.9, 1.7, 2),
        # 5: second fork, right daughter (route), winding right
        _branch([(66, 100), (77, 106), (88, 106), (98, 109), (106, 108)], 1.9, 1.8, 2),
        # 6: third fork, left daughter (route): the target branch, closed end
        _branch([(106, 108), (116, 114), (122, 124), (124, 138)], 1.8, 1.6, 5),
        # 7: third fork, right daughter (wrong): winds down-right and out
        _branch([(106, 108), (115, 101), (123, 92), (136, 84), (150, 80)], 1.8, 1.6, 5),
    ]
    return VesselTree.from_branches("fig8", branches, targets_mm=[(123, 130)])


def straight() -> VesselTree:
    """A short, nearly straight vessel with the target 45 mm ahead: the easy case on which a
    learner must succeed quickly (the learning smoke test and a sanity check for new ideas).
    The vessel ends closed past the target, so the only failure modes are stalling,
    retracting out, and jamming against the end."""
    branches = [_branch([(75, 0), (76, 20), (78, 40), (78, 62)], 2.2, 2.0, None)]
    return VesselTree.from_branches("straight", branches, targets_mm=[(78, 48)])


def fork() -> VesselTree:
    """One asymmetric fork on a small 60 × 60 mm plate: the default job's task (`make run`)
    and the learning test's. The wrong daughter goes nearly straight on (20° off the trunk)
    and out through the top edge, so always pushing forward mostly leaves the model; the
    target sits in the other daughter, 35° to the left, which the tip only enters when it is
    rolled to point there first. The small plate makes one image pixel finer than on the
    15 cm plates, so a 64 px image shows the tip's heading."""
    a_wrong, a_route = np.radians(-20.0), np.radians(35.0)
    fork_xy = np.array([30.0, 22.0])

    def ray(angle: float, lengths: list[float]) -> list[tuple[float, float]]:
        d = np.array([-np.sin(angle), np.cos(angle)])
        return [tuple(fork_xy + d * s) for s in lengths]

    branches = [
        _branch([(30, 0), (30, 8), (30, 15), tuple(fork_xy)], 2.2, 2.1, None),
        _branch(ray(a_wrong, [0, 12, 24, 40]), 2.0, 1.9, 0),  # wrong: out of the top edge
        _branch(ray(a_route, [0, 8, 16, 24]), 2.0, 1.8, 0),  # route, closed end
    ]
    target = fork_xy + 19.0 * np.array([-np.sin(a_route), np.cos(a_route)])
    return VesselTree.from_branches(
        "fork", branches, targets_mm=[tuple(target)], plate_size=(60.0, 60.0)
    )


def side_branch() -> VesselTree:
    """A side branch leaving a vessel that goes on past it, on a 60 × 80 mm plate: the shape
    of an artery's branch off the aorta, which a Y fork is not. The trunk runs straight up and
    out through the top edge (always pushing forward passes the opening and leaves the
    model); the target sits 20 mm into a narrower branch leaving 50° to the left. Entering it
    takes a tip that reaches across the trunk (``backend/wire=angled``; docs/physics.md)."""
    angle = np.radians(50.0)
    ostium = np.array([30.0, 30.0])
    d = np.array([-np.sin(angle), np.cos(angle)])
    branches = [
        _branch([(30, 0), (30, 15), tuple(ostium), (30, 55), (30, 80)], 2.2, 2.1, None),
        _branch([tuple(ostium + d * s) for s in (0, 10, 20, 28)], 1.9, 1.8, 0),  # closed end
    ]
    target = ostium + 20.0 * d
    return VesselTree.from_branches(
        "side_branch", branches, targets_mm=[tuple(target)], plate_size=(60.0, 80.0)
    )


def arch() -> VesselTree:
    """An aortic-arch-like plate: the wire comes up a descending trunk, which curves over an
    arch and down into an ascending limb that ends closed (the aortic root); three branches
    leave the outer curve of the arch, like the left subclavian, left common carotid and
    brachiocephalic arteries, each 45-55° off the trunk's course where it leaves and each
    narrower than the trunk. The trunk goes on past every opening, so always pushing forward
    runs round the arch into the root. Targets 0, 1, 2 sit 22 mm into the first, second and
    third branch (``phantom.target``). The standard wire reaches all three (scripted expert
    100 / 90 / 100 % of 10 episodes; always-forward 50 / 0 / 10 %; docs/physics.md)."""
    centre, r_arch = np.array([75.0, 78.0]), 28.0

    def on_arch(theta_deg: float) -> np.ndarray:
        t = np.radians(theta_deg)
        return centre + r_arch * np.array([np.cos(t), np.sin(t)])

    arc = [tuple(on_arch(a)) for a in (0, 30, 60, 90, 120, 150, 180)]
    trunk = [(103, 0), (103, 25), (103, 55), *arc, (47, 55), (47, 40)]
    branches = [_branch(trunk, 2.8, 2.6, None)]
    targets = []
    # (where on the arch, degrees off the trunk's course, radius, length to a closed end)
    for theta, off, radius in ((50.0, 45.0, 1.9), (80.0, 50.0, 1.8), (110.0, 55.0, 1.7)):
        ostium = on_arch(theta)
        heading = np.radians(theta + 90.0 - off)  # the trunk runs anticlockwise round the arch
        d = np.array([np.cos(heading), np.sin(heading)])
        branches.append(
            _branch([tuple(ostium + d * s) for s in (0, 12, 24, 34)], radius, radius - 0.2, 0)
        )
        targets.append(tuple(ostium + 22.0 * d))
    return VesselTree.from_branches("arch", branches, targets_mm=targets)


BUILTIN = {
    "fig1": fig1,
    "fig8": fig8,
    "straight": straight,
    "fork": fork,
    "side_branch": side_branch,
    "arch": arch,
}
