"""The learning algorithms (config group ``algo``): DSAC-AE, SAC-Discrete, continuous SAC."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch

from ..config.fields import ConfigError
from ..config.schema import ContinuousSACConfig, DiscreteSACConfig, LearnerOptions
from ..config.validate import algorithm_misfit, field_problems
from .base import Agent, Batch, ema_update, resolve_device
from .continuous_sac import ContinuousSAC
from .discrete_sac import DiscreteSAC

__all__ = [
    "Agent",
    "Batch",
    "ContinuousSAC",
    "DiscreteSAC",
    "check_fit",
    "ema_update",
    "make_agent",
    "resolve_device",
]


def check_fit(algo: LearnerOptions, obs_kind: str, action_kind: str) -> None:
    """Fail at start, with the fix, when the algorithm's config holds a value its fields do
    not allow or cannot run on this obs/action (``vasctk.config.validate``'s checks, for an
    algorithm config built in code)."""
    problems = field_problems(algo, "algo.")
    misfit = algorithm_misfit(algo, obs_kind, action_kind)
    if problems or misfit:
        raise ConfigError("; ".join([*problems, *([misfit] if misfit else [])]))


AGENTS: dict[type[LearnerOptions], Callable[[Any, tuple[int, ...], int, torch.device], Agent]] = {
    DiscreteSACConfig: DiscreteSAC,  # algo=dsac_ae, algo=sac_discrete
    ContinuousSACConfig: ContinuousSAC,  # algo=sac
}
"""The learner each ``algo`` config builds, keyed by the config's type."""


def make_agent(
    algo: LearnerOptions, obs_shape: tuple[int, ...], action_size: int, device: torch.device
) -> Agent:
    """The learner ``algo`` (a config of the ``algo`` group) names, built for these shapes."""
    return AGENTS[type(algo)](algo, obs_shape, action_size, device)
