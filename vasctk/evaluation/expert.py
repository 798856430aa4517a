"""A scripted expert that steers with privileged knowledge of the correct path.

It does what an interventionalist does with a bent-tip wire: push on through the vessel;
near a fork, stop and rotate until the tip points into the wanted branch (or as close as any
roll gets it); if the tip enters a wrong branch, pull back onto the correct path, turn the
tip the other way and try again. It reads the env's telemetry and path tracker (not the
observation), so it is an upper reference for learners, a check that every target of a
phantom can be reached, and a source of demonstrations (``vasctk record policy=expert``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..env.spaces import (
    BACKWARD,
    FORWARD,
    ROTATION_OFFSET,
    ContinuousActions,
    DiscreteActions,
    signed_angle,
)


class ExpertPolicy:
    """Call ``bind`` with the env at the start of each episode, then call with the
    observation (unused) for each action. Works with discrete and continuous actions."""

    def __init__(
        self,
        lookahead_mm: float = 8.0,
        align_deg: float = 12.0,
        retreat_steps: int = 3,
        turn_steps: int = 6,
        stall_steps: int = 6,
        overshoot: float = 0.7,
        max_aim_deg: float = 40.0,
        search_steps: int = 24,
        off_path_steps: int = 1,
        fork_lookahead_mm: float | None = 12.0,
    ) -> None:
        # None: steer at every turn of the path. A distance: steer only with a fork of the
        # path this close ahead and push straight on elsewhere, for a tip whose heading in a
        # winding vessel is set by the walls rather than by its roll (an angled tip).
        self.fork_lookahead_mm = fork_lookahead_mm
        self.search_steps, self.off_path_steps = search_steps, off_path_steps
        self.overshoot, self.max_aim = overshoot, np.radians(max_aim_deg)
        self.lookahead_mm, self.align = lookahead_mm, np.radians(align_deg)
        self.retreat_steps, self.turn_steps, self.stall_steps = (
            retreat_steps,
            turn_steps,
            stall_steps,
        )
        self.env: Any = None  # the env it steers in, once bound
        self._best_err = np.inf

    def bind(self, env: Any) -> None:
        self.env = env
        # With continuous actions the expert still makes the discrete robot's moves (1 mm,
        # 5° or 15° a step at the defaults), sent through the continuous space: its full-scale
        # ±3 mm wiggles reversed the wire at 12 mm/s, jammed it and tripped the force limit.
        self._moves = (
            DiscreteActions(env.actions.cfg) if isinstance(env.actions, ContinuousActions) else None
        )
        self._mode, self._count = "advance", 0
        self._turn_dir = 1
        self._last_error: float | None = None
        self._wiggle = False
        self._aim: float | None = None
        self._worse, self._searched, self._off_path = 0, 0, 0
        self._best_s, self._since_progress, self._pushed = -1.0, 0, False
        # alignment tolerance: align, or (after a search that found no roll reaching the
        # aim) the closest the tip came, kept while the aims ahead stay alike
        self._tol, self._best_err, self._relaxed = self.align, np.inf, False
        self._last_aim: float | None = None
        tracker = env.tracker
        on_path = (tracker.project(xy) for xy in tracker.tree.nodes[tracker.tree.branch_points()])
        self._fork_s = np.array([tracker.s[i] for d, i in on_path if d <= tracker.radius[i]])

    def __call__(self, obs: np.ndarray):
        if self.env is None:
            raise RuntimeError("ExpertPolicy.bind(env) must be called before each episode")
        tel, info, tracker = self.env.telemetry, self.env.step_info, self.env.tracker
        if info.path_s > self._best_s + 0.5:
            self._best_s, self._since_progress = info.path_s, 0
        elif self._pushed:
            self._since_progress += 1  # only straight pushes count towards a stall
        self._pushed = False
        self._off_path = 0 if info.on_path else self._off_path + 1
        # At a fork the tip crosses the carina zone, where the nearest centerline may be the
        # wrong daughter's for a step: give it a step more before calling it a wrong branch.
        if self._mode == "advance" and (
            self._off_path > self.off_path_steps or self._since_progress > self.stall_steps
        ):
            # wrong branch, or pushing without getting anywhere: back off and turn the tip
            self._mode, self._count, self._since_progress = "retreat", 0, 0
        if self._mode == "retreat":
            self._count = self._count + 1 if info.on_path else 0
            if self._count >= self.retreat_steps:
                self._mode, self._count = "turn", 0
                self._turn_dir = -self._turn_dir
            return self._action(-1.0, 0)
        if self._mode == "turn":
            self._count += 1
            if self._count >= self.turn_steps:
                self._mode, self._last_error, self._aim = "advance", None, None
                self._last_aim = None
            return self._rotate_in_place(self._turn_dir)
        if self._aim is None and not self._fork_ahead(info, tracker):
            self._pushed = True
            return self._action(1.0, 0)
        aim = self._aim
        if aim is None:
            aim = self._aim_heading(info, tracker)
            self._new_aim(aim)
        error = signed_angle(tel.tip_direction, np.array([np.cos(aim), np.sin(aim)]))
        self._best_err = min(self._best_err, abs(error))
        if self._searched > self.search_steps and not self._relaxed:
            # No roll reaches the aim here (a tip pressed flat against the wall): go back to
            # the roll that came closest and push from there, rather than push where the
            # search happened to stop.
            self._tol, self._relaxed, self._searched = self._best_err + 0.5 * self.align, True, 0
        if abs(error) < self._tol or self._searched > self.search_steps:
            # aligned (or not even the closest roll is found again): push, then aim afresh
            self._last_aim, self._aim, self._last_error, self._pushed = aim, None, None, True
            return self._action(1.0, 0)
        if self._last_error is not None and abs(error) > abs(self._last_error) + 0.02:
            self._worse += 1
            if self._worse >= 2:  # two steps worse, not one: wiggling alone moves the tip
                self._turn_dir, self._worse = -self._turn_dir, 0
        else:
            self._worse = 0
        self._last_error = error
        self._searched += 1
        # fine turns near the aim, or each step overshoots it and the search oscillates
        return self._rotate_in_place(self._turn_dir, fast=abs(error) > 2.5 * self.align)

    def _fork_ahead(self, info, tracker) -> bool:
        if self.fork_lookahead_mm is None:
            return True
        ahead = self._fork_s - tracker.s[info.path_index]
        return bool(
            np.any((ahead > -tracker.radius[info.path_index]) & (ahead < self.fork_lookahead_mm))
        )

    def _new_aim(self, aim: float) -> None:
        self._aim, self._worse, self._searched, self._best_err = aim, 0, 0, np.inf
        last = self._last_aim
        if last is None or abs(signed_angle(_unit(aim), _unit(last))) > self.align:
            self._tol, self._relaxed = self.align, False

    def _aim_heading(self, info, tracker) -> float:
        """The heading to point the tip at: past the path's turn ahead (overshoot), since
        at a fork the tip must point well into the wanted daughter, not along the bisector
        where the carina splits the two; at most ``max_aim`` off the path, which is what a
        bent tip reaches."""
        here = tracker.directions[info.path_index]
        k = min(len(tracker.points) - 1, info.path_index + int(self.lookahead_mm / tracker.spacing))
        turn = signed_angle(here, tracker.directions[k])
        aim = np.clip((1.0 + self.overshoot) * turn, -self.max_aim, self.max_aim)
        return float(np.arctan2(here[1], here[0]) + aim)

    def _rotate_in_place(self, direction: int, fast: bool = True):
        # alternate a little forward and back so the wire turns without moving on
        self._wiggle = not self._wiggle
        return self._action(1.0 if self._wiggle else -1.0, direction, fast)

    def _action(self, translation: float, rotation: int, fast: bool = True):
        base = FORWARD if translation > 0 else BACKWARD
        action = base + (ROTATION_OFFSET[(rotation, fast)] if rotation else 0)
        if self._moves is None:  # discrete actions
            return action
        return self.env.actions.action_for(self._moves.command(action))


def _unit(angle: float) -> np.ndarray:
    return np.array([np.cos(angle), np.sin(angle)])
