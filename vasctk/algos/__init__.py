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

DISCRETE = ("dsac_ae", "sac_discrete")
CONTINUOUS = ("sac",)
AUX_LOSSES = ("focal", "ce", "none")


def check_fit(algo, obs_kind: str, action_kind: str) -> None:
    """Fail at start, with the fix, when the algorithm cannot run on this obs/action."""
    name = algo.name
    if name not in DISCRETE + CONTINUOUS:
        raise ValueError(f"algo.name='{name}' is unknown: use dsac_ae, sac_discrete or sac")
    check_precision(algo.precision)
    if name in DISCRETE and action_kind != "discrete":
        raise ValueError(f"algo={name} chooses among the 10 discrete actions: use action=discrete")
    if name in CONTINUOUS and action_kind != "continuous":
        raise ValueError("algo=sac outputs continuous commands: use action=continuous")
    if name in DISCRETE:
        if algo.aux_loss not in AUX_LOSSES:
            raise ValueError(f"algo.aux_loss='{algo.aux_loss}' is unknown: use focal, ce or none")
        if name == "dsac_ae" and algo.aux_loss == "none":
            raise ValueError(
                "algo=dsac_ae needs a reconstruction loss (algo.aux_loss=focal or ce); "
                "without one it is algo=sac_discrete"
            )
        if name == "sac_discrete" and algo.aux_loss != "none":
            raise ValueError("algo=sac_discrete has no decoder: leave algo.aux_loss=none")
    if name == "dsac_ae" and obs_kind != "image":
        raise ValueError(
            "algo=dsac_ae reconstructs the paper's 2-channel images: use obs=image "
            "(for obs=state use algo=sac_discrete, or algo=sac action=continuous)"
        )


def make_agent(algo, obs_shape: tuple[int, ...], action_size: int, device: torch.device) -> Agent:
    if algo.name in DISCRETE:
        return DiscreteSAC(algo, obs_shape, action_size, device)
    return ContinuousSAC(algo, obs_shape, action_size, device)
