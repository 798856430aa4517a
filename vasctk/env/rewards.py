"""Reward terms of the DSAC-AE paper (Sec. 2.1) and the thesis's path-following reward.

Each term maps (previous step, current step) to a number; a [`Reward`][vasctk.env.rewards.Reward]
sums the terms a preset names and reports each term, so an ablation can be read off the logs. Each
term extends its config (``config/rewards.py``), where its constants and their defaults are.
Distances in the paper's terms are in its pixels (140 px across the 15 cm plate).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..config.rewards import DenseTerm, PathFollowingTerm, RewardConfig, SafeTerm, SparseTerm
from ..phantoms.tracking import StepInfo


class SparseReward(SparseTerm):
    """+bonus when the tip is within the target radius (paper: 400 within 5 px)."""

    name = "sparse"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return self.bonus if cur.reached_target else 0.0


class DenseReward(DenseTerm):
    """Approach along the correct path (paper Sec. 2.1, sub-reward 2).

    On the path at both steps: the decrease in Dijkstra distance to the target (px).
    Entering a wrong branch: −wrong_branch; coming back from it to the correct path:
    +refund (the paper: 20 and 20, so an excursion costs nothing). Leaving the vascular
    model: −out_of_model.
    """

    name = "dense"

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
class SafeReward(SafeTerm):
    """−penalty when the robot-wire force exceeds the safe threshold (N, the task's)."""

    threshold: float = field(kw_only=True)
    name = "safe"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return -self.penalty if cur.force > self.threshold else 0.0


class PathFollowingReward(PathFollowingTerm):
    """The thesis's reward (its Algorithm 3) for one device; distances in cm as there.

    r = scale · (r_goal + 10·progress·alignment − 0.7·deviation[>radius] − k_bend·Σψ² − 0.5)
    """

    name = "path_following"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        r_goal = self.goal if cur.target_distance_euclid / 10.0 < self.goal_radius_cm else 0.0
        clip = self.progress_clip_cm
        progress = np.clip((cur.path_s - prev.path_s) / 10.0, -clip, clip)
        align = max(1.0 + 0.5 * float(np.clip(cur.heading_alignment, -1.0, 1.0)), 0.8)
        r_progress = self.progress_gain * progress * align
        dev_cm = cur.deviation / 10.0
        r_lat = -self.deviation_gain * dev_cm if dev_cm > cur.lumen_radius / 10.0 else 0.0
        r_bend = -self.bend_gain * cur.bend_energy
        return self.scale * (r_goal + r_progress + r_lat + r_bend - self.step_penalty)


class RewardTerm(Protocol):
    """What a term is: a name and (previous step, this step) → its reward."""

    name: str

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float: ...


class Reward:
    """Sum of the terms; ``__call__`` returns (total, {term: value})."""

    def __init__(self, terms: list[RewardTerm]) -> None:
        if not terms:
            raise ValueError(
                "reward: no terms enabled; list at least one in reward.terms (e.g. "
                "reward.terms=[sparse,dense,safe]) or reward.extra_terms"
            )
        self.terms = terms

    def __call__(self, prev: StepInfo, cur: StepInfo) -> tuple[float, dict]:
        parts = {term.name: float(term(prev, cur)) for term in self.terms}
        return float(sum(parts.values())), parts


def make_reward(cfg: RewardConfig, force_threshold: float) -> Reward:
    """The terms ``cfg`` switches on, then the user's own (``reward.extra_terms``);
    ``force_threshold`` (N, ``env.force_threshold``) is what the safe term calls unsafe."""
    terms = [term.build(force_threshold) for term in cfg.chosen()]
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
