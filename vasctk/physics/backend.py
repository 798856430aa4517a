"""The one interface the environment talks to, whatever moves the wire.

The env sends a [`RobotCommand`][vasctk.physics.backend.RobotCommand] each action interval and gets
[`Telemetry`][vasctk.physics.backend.Telemetry] back; rewards, observations and terminations read
only telemetry, so PyBullet, a replayed recording and a serial robot are interchangeable behind it.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from ..phantoms.tree import VesselTree

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RobotCommand:
    """Speeds for one action interval: translation (mm/s, + inserts) and rotation (rad/s, + CCW)."""

    translation_speed: float
    rotation_speed: float


@dataclass(frozen=True)
class StartState:
    """Where an episode starts: tip this far past the outset (mm), wire rolled by this (rad)."""

    insertion: float
    rotation: float


@dataclass
class Telemetry:
    """What a backend reports after each action (plate coordinates, mm).

    ``wire_points`` is the wire's centerline from proximal to tip, where the backend knows it
    (simulation, replay); a camera-only backend can give ``wire_mask`` instead.
    ``force`` is the robot-wire force along the insertion axis (N), the analogue of the paper's
    motor current. ``end_of_data`` says the backend cannot go on (a replayed episode is over);
    the env then truncates the episode. ``safety_stop`` says the robot was stopped for safety
    (over-current); the episode ends there (terminated). ``diverged`` says the simulator blew
    up this step: the env truncates without reward. ``extras`` are backend facts the env
    passes on in its step info (e.g. whether the agent's action agreed with a recording's).
    """

    tip: np.ndarray
    tip_direction: np.ndarray
    wire_points: np.ndarray | None
    force: float
    insertion: float
    rotation: float
    time: float
    wire_mask: np.ndarray | None = None
    bend_angles: np.ndarray | None = None
    end_of_data: bool = False
    safety_stop: bool = False
    diverged: bool = False
    extras: dict[str, float] = field(default_factory=dict)


class StepBudget(Protocol):
    """What a simulated wire's parameters say of its steps (both simulators' have these)."""

    substeps: int
    max_refinements: int
    divergence_mm: float


class Backend(ABC):
    """Moves the wire in a phantom."""

    phantom: VesselTree

    @abstractmethod
    def reset(self, start: StartState, seed: int | None = None) -> Telemetry:
        """Put the wire at ``start`` and report where it is."""

    @abstractmethod
    def step(self, command: RobotCommand, duration: float) -> Telemetry:
        """Drive the robot with ``command`` for ``duration`` seconds and report."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the simulator, file or port."""


def step_rerun_finer(
    advance: Callable[[int], Telemetry],
    restore: Callable[[], None],
    params: StepBudget,
    command: RobotCommand,
    duration: float,
    last_tip: np.ndarray,
    unstable: Callable[[], bool] = lambda: False,
) -> tuple[Telemetry, int]:
    """A simulator's step (``advance`` at ``params.substeps``), rerun from its start
    (``restore``) at twice as many substeps while it blows up, at most
    ``params.max_refinements`` times; returns the telemetry, marked ``diverged`` if the last
    try blew up too, and the substeps of that try.

    A solver blow-up flings links metres away in one step (a non-finite state, the tip
    further from ``last_tip`` than the commanded travel + ``params.divergence_mm``, or what
    ``unstable`` reports); nothing
    after it is physics, so the env truncates the episode rather than let a learner train on
    it. The solver blows up where its time step is too coarse for that moment (a wire
    pressed hard into a wall); finer steps only there cost nothing while the wire moves
    freely."""
    substeps, refinements = params.substeps, params.max_refinements
    reach = abs(command.translation_speed) * duration + params.divergence_mm
    for refinement in range(refinements + 1):
        tel = advance(substeps)
        jump = float(np.linalg.norm(tel.tip - last_tip))
        points = tel.wire_points if tel.wire_points is not None else tel.tip
        blew_up = not np.all(np.isfinite(points)) or jump > reach or unstable()
        if not blew_up or refinement == refinements:
            break
        log.debug(
            "simulation diverged at t=%.1f s at %d substeps: rerun at %d",
            tel.time,
            substeps,
            2 * substeps,
        )
        restore()
        substeps *= 2
    if blew_up:
        log.warning(
            "simulation diverged at t=%.1f s (tip jumped %.0f mm at %d substeps): "
            "episode ends here",
            tel.time,
            jump,
            substeps,
        )
        tel.diverged = True
    return tel, substeps
