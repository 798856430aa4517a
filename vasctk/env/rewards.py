"""Reward terms of the DSAC-AE paper (Sec. 2.1) and the thesis's path-following reward.

Each term maps (previous step, current step) to a number; a :class:`Reward` sums the terms a
preset names and reports each term, so an ablation can be read off the logs.
Distances in the paper's terms are in its pixels (140 px across the 15 cm plate).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from ..config.schema import RewardConfig
from ..phantoms.tracking import StepInfo


@dataclass
class SparseReward:
    """+bonus when the tip is within the target radius (paper: 400 within 5 px)."""

    bonus: float = 400.0
    name: str = "sparse"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return self.bonus if cur.reached_target else 0.0


@dataclass
class DenseReward:
    """Approach along the correct path (paper Sec. 2.1, sub-reward 2).

    On the path at both steps: the decrease in Dijkstra distance to the target (px).
    Entering a wrong branch: −20; coming back from it to the correct path: +``refund``
    (the paper: +20, so an excursion costs nothing; ``reward=shaped`` refunds 0).
    Leaving the vascular model: −50.
    """

    wrong_branch: float = 20.0
    out_of_model: float = 50.0
    refund: float = 20.0
    name: str = "dense"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        if not cur.in_model:
            return -self.out_of_model
        if prev.on_path and cur.on_path:
            return prev.distance_to_target_px - cur.distance_to_target_px
        if prev.on_path and not cur.on_path:
            return -self.wrong_branch
        if not prev.on_path and cur.on_path:
            return self.refund
        return 0.0


@dataclass
class SafeReward:
    """−penalty when the robot-wire force exceeds the safe threshold (paper: −200)."""

    penalty: float = 200.0
    threshold: float = 7e-4  # N (reward.force_threshold)
    name: str = "safe"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return -self.penalty if cur.force > self.threshold else 0.0


@dataclass
class PathFollowingReward:
    """The thesis's reward (its Algorithm 3) for one device; distances in cm as there.

    r = scale · (r_goal + 10·progress·alignment − 0.7·deviation[>radius] − k_bend·Σψ² − 0.5)
    """

    goal: float = 50.0
    goal_radius_cm: float = 0.5
    progress_gain: float = 10.0
    progress_clip: float = 4.0
    deviation_gain: float = 0.7
    bend_gain: float = 0.005
    step_penalty: float = 0.5
    scale: float = 0.1
    name: str = "path_following"

    def __call__(
        self, prev: StepInfo, cur: StepInfo, alignment: float = 1.0, radius_cm: float = 0.2
    ) -> float:
        r_goal = self.goal if cur.target_distance_euclid / 10.0 < self.goal_radius_cm else 0.0
        progress = np.clip(
            (cur.path_s - prev.path_s) / 10.0, -self.progress_clip, self.progress_clip
        )
        align = max(1.0 + 0.5 * float(np.clip(alignment, -1.0, 1.0)), 0.8)
        r_progress = self.progress_gain * progress * align
        dev_cm = cur.deviation / 10.0
        r_lat = -self.deviation_gain * dev_cm if dev_cm > radius_cm else 0.0
        r_bend = -self.bend_gain * cur.bend_energy
        return self.scale * (r_goal + r_progress + r_lat + r_bend - self.step_penalty)


class Reward:
    """Sum of the named terms; ``__call__`` returns (total, {term: value})."""

    def __init__(self, terms: list) -> None:
        if not terms:
            raise ValueError("reward: no terms enabled; enable at least one in reward=...")
        self.terms = terms

    def __call__(self, prev: StepInfo, cur: StepInfo, **context: float) -> tuple[float, dict]:
        parts = {}
        for term in self.terms:
            if isinstance(term, PathFollowingReward):
                parts[term.name] = float(term(prev, cur, **context))
            else:
                parts[term.name] = float(term(prev, cur))
        return float(sum(parts.values())), parts


def make_reward(cfg: RewardConfig) -> Reward:
    """The terms ``cfg`` switches on, then the user's own (``reward.extra_terms``)."""
    terms = []
    if cfg.sparse:
        terms.append(SparseReward(bonus=cfg.sparse_bonus))
    if cfg.dense:
        terms.append(
            DenseReward(
                wrong_branch=cfg.wrong_branch,
                out_of_model=cfg.out_of_model,
                refund=cfg.wrong_branch_refund,
            )
        )
    if cfg.safe:
        terms.append(SafeReward(penalty=cfg.safe_penalty, threshold=cfg.force_threshold))
    if cfg.path_following:
        terms.append(
            PathFollowingReward(
                goal=cfg.pf_goal,
                progress_gain=cfg.pf_progress_gain,
                deviation_gain=cfg.pf_deviation_gain,
                bend_gain=cfg.pf_bend_gain,
                step_penalty=cfg.pf_step_penalty,
                scale=cfg.pf_scale,
            )
        )
    terms += [load_reward_term(path) for path in cfg.extra_terms]
    return Reward(terms)


def load_reward_term(path: str):
    """``module:Class`` → an instance; a clear error for each way the path can be wrong."""
    module_name, _, attr = path.partition(":")
    hint = "give reward.extra_terms=[module:Class], the module importable (on PYTHONPATH)"
    if not module_name or not attr:
        raise ValueError(f"reward.extra_terms: '{path}' is not module:Class; {hint}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"reward.extra_terms: cannot import '{module_name}' ({e}); {hint}") from e
    cls = getattr(module, attr, None)
    if cls is None:
        raise ValueError(f"reward.extra_terms: '{module_name}' has no '{attr}'; {hint}")
    term = cls()
    if not callable(term) or not isinstance(getattr(term, "name", None), str):
        raise ValueError(
            f"reward.extra_terms: {path} needs a `name` (str) and `__call__(prev, cur)` "
            "returning the term's reward"
        )
    return term
