"""The ``reward`` group: which terms are summed, each term's constants in one place.

``reward.terms`` lists the terms summed, in order: ``reward=dense`` is the paper's ``full``
with ``terms: [dense, safe]``; each term's constants sit in its own node, whether it is
listed or not (``reward.dense.refund=0`` changes one; ``reward.terms=[path_following]``
sums the thesis's term alone). The formulas are the env's (``env/rewards.py``: ``make_term``
builds each term from its config), so the config stays a leaf. What counts as reaching the
target and as an unsafe force is the task's, not a reward's: ``env.target_radius_px`` and
``env.force_threshold``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .fields import (
    NON_NEGATIVE,
    POSITIVE,
    ranged,
)


@dataclass
class SparseTerm:
    """+bonus when the tip is within the target radius (paper Sec. 2.1: 400 within 5 px)."""

    bonus: float = ranged(400.0, NON_NEGATIVE)


@dataclass
class DenseTerm:
    """Approach along the correct path; −wrong_branch entering a wrong branch, +refund coming
    back (the paper's 20 makes an excursion free; ``reward=shaped`` refunds 0), −out_of_model
    leaving the vessel (paper Sec. 2.1, sub-reward 2)."""

    wrong_branch: float = ranged(20.0, NON_NEGATIVE)
    refund: float = ranged(20.0, NON_NEGATIVE)
    out_of_model: float = ranged(50.0, NON_NEGATIVE)


@dataclass
class SafeTerm:
    """−penalty on every step whose robot-wire force exceeds ``env.force_threshold``
    (paper: −200)."""

    penalty: float = ranged(200.0, NON_NEGATIVE)


@dataclass
class PathFollowingTerm:
    """The thesis's reward for one device (its Algorithm 3), distances in cm as there:
    scale · (goal[within goal_radius_cm] + progress_gain · progress · alignment
    − deviation_gain · deviation[beyond the lumen] − bend_gain · Σψ² − step_penalty)."""

    goal: float = 50.0
    goal_radius_cm: float = ranged(0.5, NON_NEGATIVE)
    progress_gain: float = 10.0
    progress_clip_cm: float = ranged(4.0, POSITIVE)
    deviation_gain: float = 0.7
    bend_gain: float = 0.005
    step_penalty: float = 0.5
    scale: float = 0.1


TermConfig = SparseTerm | DenseTerm | SafeTerm | PathFollowingTerm


@dataclass
class RewardConfig:
    """The terms summed (``terms``, in that order) and each term's constants (paper Sec.
    2.1; thesis Algorithm 3). Defaults: the paper's ``full`` reward."""

    name: str = "full"
    terms: list[str] = field(default_factory=lambda: ["sparse", "dense", "safe"])
    sparse: SparseTerm = field(default_factory=SparseTerm)
    dense: DenseTerm = field(default_factory=DenseTerm)
    safe: SafeTerm = field(default_factory=SafeTerm)
    path_following: PathFollowingTerm = field(default_factory=PathFollowingTerm)
    # your own terms, summed after the ones above: "module:Class" import paths, each class
    # built with no arguments, with a `name` and `__call__(prev, cur) -> float` on StepInfo
    # (examples/custom_reward_term.py), e.g. reward.extra_terms=[my_terms:WallContact]
    extra_terms: list[str] = field(default_factory=list)

    def chosen(self) -> list[TermConfig]:
        """The configs of the terms ``terms`` lists, in its order; a clear error for a name
        that is no term or is listed twice."""
        unknown = [t for t in self.terms if t not in BUILT_IN_TERMS]
        if unknown:
            raise ValueError(
                f"reward.terms={list(self.terms)}: {', '.join(map(str, unknown))} is no reward "
                f"term; choose from {', '.join(BUILT_IN_TERMS)} (your own go in "
                "reward.extra_terms)"
            )
        twice = sorted({t for t in self.terms if list(self.terms).count(t) > 1})
        if twice:
            raise ValueError(f"reward.terms={list(self.terms)}: {', '.join(twice)} listed twice")
        return [getattr(self, t) for t in self.terms]


BUILT_IN_TERMS = ("sparse", "dense", "safe", "path_following")
