"""A reward term of your own, for ``reward.extra_terms=[my_reward_terms:WallContact]``.

A term has a ``name`` (its column ``reward_<name>`` in the step info and in recordings) and
``__call__(prev, cur) -> float`` on the tracker's :class:`~vasctk.phantoms.tracking.StepInfo` of the
previous and the current step (tip position, progress along the correct path, contact
force, bend energy, ...). It is built with no arguments, in every process that steps an
environment, so it lives in a module that is importable there (this folder on PYTHONPATH).
"""

from __future__ import annotations

from vasctk.phantoms.tracking import StepInfo


class WallContact:
    """-1 per mN of contact force: pressing on the wall costs in proportion, below the
    paper's safety threshold (the `safe` term's flat -200 above 0.7 mN)."""

    name = "wall_contact"
    per_mN = 1.0

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return -self.per_mN * cur.force * 1e3


class Progress:
    """+10 per unit of progress along the correct path (a dense term in the thesis's spirit)."""

    name = "progress"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return 10.0 * (cur.progress - prev.progress)
