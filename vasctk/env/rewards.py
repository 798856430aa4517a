"""Reward terms of the DSAC-AE paper (Sec. 2.1) and the thesis's path-following reward.

Each term maps (previous step, current step) to a number; a [`Reward`][vasctk.env.rewards.Reward]
sums the terms a preset names and reports each term, so an ablation can be read off the logs. Each
term reads its constants from its config (``config/rewards.py``, where they and their defaults
are); [`make_term`][vasctk.env.rewards.make_term] picks the term for a config by its type.
Distances in the paper's terms are in its pixels (140 px across the 15 cm plate).
"""

from __future__ import annotations

import importlib
from typing import Protocol

import numpy as np

from ..config.rewards import (
    DenseTerm,
    PathFollowingTerm,
    RewardConfig,
    SafeTerm,
    SparseTerm,
    TermConfig,
)
from ..phantoms.tracking import StepInfo


class SparseReward:
    """+bonus when the tip is within the target radius (paper: 400 within 5 px)."""

    name = "sparse"

    def __init__(self, cfg: SparseTerm) -> None:
        self.bonus = cfg.bonus

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return self.bonus if cur.reached_target else 0.0


class DenseReward:
    """Approach along the correct path (paper Sec. 2.1, sub-reward 2).

    On the path at both steps: the decrease in Dijkstra distance to the target (px).
    Entering a wrong branch: −wrong_branch; coming back from it to the correct path:
    +refund (the paper: 20 and 20, so an excursion costs nothing). Leaving the vascular
    model: −out_of_model.
    """

    name = "dense"

    def __init__(self, cfg: DenseTerm) -> None:
        self.wrong_branch, self.refund = cfg.wrong_branch, cfg.refund
        self.out_of_model = cfg.out_of_model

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


class SafeReward:
    """−penalty when the robot-wire force exceeds the safe threshold (N, the task's)."""

    name = "safe"

    def __init__(self, cfg: SafeTerm, threshold: float) -> None:
        self.penalty, self.threshold = cfg.penalty, threshold

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return -self.penalty if cur.force > self.threshold else 0.0


class PathFollowingReward:
    """The thesis's reward (its Algorithm 3) for one device; distances in cm as there.

    r = scale · (r_goal + 10·progress·alignment − 0.7·deviation[>radius] − k_bend·Σψ² − 0.5)
    """

    name = "path_following"

    def __init__(self, cfg: PathFollowingTerm) -> None:
        self.cfg = cfg

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        c = self.cfg
        r_goal = c.goal if cur.target_distance_euclid / 10.0 < c.goal_radius_cm else 0.0
        clip = c.progress_clip_cm
        progress = np.clip((cur.path_s - prev.path_s) / 10.0, -clip, clip)
        align = max(1.0 + 0.5 * float(np.clip(cur.heading_alignment, -1.0, 1.0)), 0.8)
        r_progress = c.progress_gain * progress * align
        dev_cm = cur.deviation / 10.0
        r_lat = -c.deviation_gain * dev_cm if dev_cm > cur.lumen_radius / 10.0 else 0.0
        r_bend = -c.bend_gain * cur.bend_energy
        return c.scale * (r_goal + r_progress + r_lat + r_bend - c.step_penalty)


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
    terms = [make_term(term, force_threshold) for term in cfg.chosen()]
    terms += [load_reward_term(path) for path in cfg.extra_terms]
    return Reward(terms)


def make_term(cfg: TermConfig, force_threshold: float) -> RewardTerm:
    """The reward term ``cfg`` configures, picked by the config's type; ``force_threshold``
    (N) is what the safe term calls unsafe."""
    match cfg:
        case SparseTerm():
            return SparseReward(cfg)
        case DenseTerm():
            return DenseReward(cfg)
        case SafeTerm():
            return SafeReward(cfg, force_threshold)
        case PathFollowingTerm():
            return PathFollowingReward(cfg)
    raise TypeError(f"{type(cfg).__name__} configures no reward term of env/rewards.py")


def load_reward_term(path: str) -> RewardTerm:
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
