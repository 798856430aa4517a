"""Torque transmission (backend.wire.torsion): the tip's roll against the robot's while it
turns the wire in place, in a straight vessel and in a wavy one the wire is pushed into to
its closed end. Plot: outputs/bench_torsion.png (docs/physics.md, "Torque")."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config.compose import compose
from ..phantoms.tree import Branch, VesselTree
from ..physics.backend import RobotCommand, StartState
from ..physics.pybullet_backend import PyBulletBackend


def straight_vessel() -> VesselTree:
    """Exactly straight and 140 mm long, unlike the built-in ``straight`` (62 mm, slightly
    bent): the wire's own torsional lag, with no wall contact from curvature."""
    path = np.array([[75.0, 0.0], [75.0, 140.0]])
    return VesselTree.from_branches(
        "straight_140mm", [Branch(path, 2.2, None)], targets_mm=[(75.0, 130.0)]
    )


def wavy_vessel() -> VesselTree:
    """Closed-ended, bends of ~7 mm radius: a wire pushed to its end lies on the walls."""
    y = np.linspace(0.0, 130.0, 200)
    x = 75.0 + 6.0 * np.sin(2 * np.pi * np.clip(y - 10.0, 0.0, None) / 40.0)
    path = np.stack([x, y], axis=1)
    return VesselTree.from_branches("wavy", [Branch(path, 2.2, None)], targets_mm=[tuple(path[-1])])


def roll_curve(
    tree: VesselTree, torsion: str, push_steps: int, turn_steps: int = 24
) -> tuple[np.ndarray, np.ndarray]:
    """Push ``push_steps`` × 2 mm, then turn 15° a step: (commanded, tip) roll in degrees,
    both from where the turning began."""
    # the torsion model alone: a robot held at the walls would also stop turning where the
    # rolled tip meets one, and the curve would show the hold, not the shaft
    wire = compose([f"backend.wire.torsion={torsion}", "backend.wire.wall_limit_mm=null"])
    wire = wire.backend.wire
    backend = PyBulletBackend(tree, wire)
    backend.reset(StartState(insertion=5.0, rotation=0.0))
    for _ in range(push_steps):
        backend.step(RobotCommand(4.0, 0.0), 0.5)
    start_tip, rows = backend.tip_roll, []
    for i in range(turn_steps):
        backend.step(RobotCommand(0.0, np.radians(30.0)), 0.5)
        rows.append((15.0 * (i + 1), np.degrees(backend.tip_roll - start_tip)))
    backend.close()
    commanded, tip = np.array(rows).T
    return commanded, tip


def run(plot: Path | None = Path("outputs/bench_torsion.png")) -> dict[str, float]:
    curves = {
        "straight, elastic": roll_curve(straight_vessel(), "elastic", 20, 48),
        "wavy, pushed to its end, elastic": roll_curve(wavy_vessel(), "elastic", 70, 48),
        "wavy, pushed to its end, rigid (1:1)": roll_curve(wavy_vessel(), "rigid", 70, 48),
    }
    out = {}
    for name, (commanded, tip) in curves.items():
        lag = commanded - tip
        out[f"tip roll lag deg median, {name}"] = float(np.median(lag))
        out[f"tip roll lag deg max, {name}"] = float(lag.max())
        out[f"tip roll largest step deg (robot: 15), {name}"] = float(np.diff(tip).max())
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for name, (commanded, tip) in curves.items():
            ax.plot(commanded, tip, label=name, drawstyle="steps-post")
        ax.plot([0, 720], [0, 720], color="grey", lw=0.5, ls="--")
        ax.set(
            xlabel="robot's roll (deg)", ylabel="tip's roll (deg)", title="Torque along the shaft"
        )
        ax.legend(fontsize=8)
        plot.parent.mkdir(parents=True, exist_ok=True)
        fig.tight_layout()
        fig.savefig(plot, dpi=120)
        plt.close(fig)
    return out
