"""The learning algorithms (config group ``algo``): DSAC-AE, SAC-Discrete, continuous SAC."""

from __future__ import annotations

import torch

from .base import Agent, Batch, ema_update, resolve_device
from .continuous_sac import ContinuousSAC
from .discrete_sac import DiscreteSAC
from .networks import check_precision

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


def check_fit(algo, obs_kind: str, action_kind: str) -> None:
    """Fail at start, with the fix, when the algorithm cannot run on this obs/action (each
    algorithm config says what it needs) or the precision is unknown."""
    problem = algo.fit_problem(obs_kind, action_kind)
    if problem:
        raise ValueError(problem)
    check_precision(algo.precision)


def make_agent(algo, obs_shape: tuple[int, ...], action_size: int, device: torch.device) -> Agent:
    """The learner ``algo`` (a config of the ``algo`` group) names, built for these shapes."""
    return algo.agent_class()(algo, obs_shape, action_size, device)
