"""The wire's layout, shared by the simulators: how long each link is and how the tip is
bent. Reads only the fields both wires' parameters have (``backend.wire``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Protocol

import numpy as np


class WireLayout(Protocol):
    """What the layout reads of either wire's parameters (read-only here)."""

    @property
    def link_length(self) -> float: ...
    @property
    def proximal_link_length(self) -> float: ...
    @property
    def distal_length(self) -> float: ...
    @property
    def n_links(self) -> int: ...
    @property
    def tip_links(self) -> int: ...
    @property
    def tip_angle_deg(self) -> float: ...
    @property
    def tip_shape(self) -> str: ...
    @property
    def substeps(self) -> int: ...


def shaft_lengths(prm: WireLayout, needed: float) -> np.ndarray:
    """Each shaft link's length, proximal first: ``link_length`` within ``distal_length`` of
    the tip, ``proximal_link_length`` (if set) behind that, ``needed`` mm in all (or
    ``n_links`` links of ``link_length``)."""
    L, Lp = prm.link_length, prm.proximal_link_length or prm.link_length
    if prm.n_links:
        return np.full(prm.n_links, L)
    n_distal = int(np.ceil(min(prm.distal_length, needed) / L))
    n_proximal = max(0, int(np.ceil((needed - n_distal * L) / Lp)))
    return np.array([Lp] * n_proximal + [L] * n_distal, dtype=float)


def tip_rest(prm: WireLayout) -> np.ndarray:
    """Rest angle of each pre-bent joint, proximal first (rad)."""
    k, total = prm.tip_links, np.radians(prm.tip_angle_deg)
    if prm.tip_shape == "angled":
        return np.array([total] + [0.0] * (k - 1))
    return np.full(k, total / k)


def wrap_angle(angle: float) -> float:
    """``angle`` in [-π, π)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def roll_schedule(
    rotation: float,
    speed: float,
    dt: float,
    substeps: int,
    roll_from: float,
    roll_to: float | None,
) -> Iterator[tuple[float, float]]:
    """The robot's angle and the tip's after each of a step's substeps: the robot turns at
    ``speed``; the tip follows it 1:1 (``roll_to`` None) or goes from ``roll_from`` to
    ``roll_to`` evenly (where the torsion model put it for this step)."""
    for i in range(substeps):
        rotation += speed * dt
        tip = (
            rotation if roll_to is None else roll_from + (roll_to - roll_from) * (i + 1) / substeps
        )
        yield rotation, tip
