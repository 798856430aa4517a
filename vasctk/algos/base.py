"""What every agent shares: the batch layout, the EMA target update, save/load."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from tensordict import TensorDictBase
from torch import nn

if TYPE_CHECKING:
    from ..config.schema import LearnerOptions
    from .networks import FlatEncoder, TwinQ
    from .pixels import PixelEncoder


@dataclass
class Batch:
    """One sampled minibatch, unpacked from the replay buffer's TensorDict.

    ``not_terminal`` is 1 − terminated, not 1 − done: a step-limit truncation still
    bootstraps from V(o_{t+1}). ``discount`` is γ^k per transition when the buffer holds
    k-step returns (``algo.n_step`` > 1), else None (the loss uses γ).
    """

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    next_obs: torch.Tensor
    not_terminal: torch.Tensor
    discount: torch.Tensor | None = None
    demo: torch.Tensor | None = None  # True where the transition is a demonstration

    @classmethod
    def from_tensordict(cls, td: TensorDictBase, device: torch.device) -> Batch:
        td = td.to(device, non_blocking=True)
        return cls(
            obs=td["observation"],
            action=td["action"],
            reward=td["next", "reward"].reshape(-1).float(),
            next_obs=td["next", "observation"],
            not_terminal=1.0 - td["next", "terminated"].reshape(-1).float(),
            discount=td["next", "discount"].reshape(-1).float()
            if ("next", "discount") in td.keys(include_nested=True)
            else None,
        )


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The mean of ``x`` over the rows where ``mask`` is True (0 where there are none),
    without indexing by the mask: on a GPU that would wait for the count, a host sync."""
    w = mask.to(x.dtype)
    return (x * w).sum() / w.sum().clamp_min(1.0)


@torch.no_grad()
def ema_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """θ̄ ← (1 − τ) θ̄ + τ θ (exponential moving average; thesis Eq. 2.4 with τ ↔ 1 − τ)."""
    targets: list[torch.Tensor] = list(target.parameters())
    sources: list[torch.Tensor] = list(source.parameters())
    if len(targets) != len(sources):
        raise ValueError("EMA target and source networks differ in their parameters")
    if targets:  # obs=state without a normaliser: the encoder has no parameters
        # one multi-tensor kernel rather than a small one per parameter
        torch._foreach_lerp_(targets, sources, tau)


def adam(params, **kwargs) -> torch.optim.Adam:
    """Adam with the fused kernel (one pass over all of a group's tensors; the same update
    as the per-tensor loop, which on CPU cost as much as a small network's backward)."""
    return torch.optim.Adam(params, fused=True, **kwargs)


def resolve_device(name: str) -> torch.device:
    """``auto`` → the GPU when one is present, else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    dev = torch.device(name)
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={name} was asked for but no CUDA GPU is visible: use device=cpu")
    return dev


class Agent:
    """Holds the networks, optimisers and temperature; subclasses define ``update``."""

    name: str
    cfg: LearnerOptions
    device: torch.device
    encoder: PixelEncoder | FlatEncoder
    actor: nn.Module
    critic: TwinQ
    target_encoder: PixelEncoder | FlatEncoder
    target_critic: TwinQ
    modules: dict[str, nn.Module]
    optimizers: dict[str, torch.optim.Optimizer]
    log_alpha: torch.Tensor
    updates: int

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp()

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        """One learner step. Returns detached scalar tensors: turning them into floats here
        would force a device sync per loss per update; the trainer converts when it logs."""
        raise NotImplementedError

    def pretrain_autoencoder(self, obs: torch.Tensor) -> float:
        """One auto-encoder update on ``obs`` (``algo.pretrain_ae_steps``); its loss."""
        raise ValueError(f"algo={self.name} has no decoder to pre-train")

    @torch.no_grad()
    def observe(self, obs: torch.Tensor) -> None:
        """Newly collected observations: they update the input normaliser, if there is one.
        The target network's copy takes the same statistics (it must read its inputs on the
        same scale); they change nowhere else, so EMA updates leave them alone."""
        normalizer = getattr(self.encoder, "normalizer", None)
        if normalizer is not None:
            normalizer.update(obs.to(self.device))
            self.target_encoder.get_submodule("normalizer").load_state_dict(normalizer.state_dict())

    def _with_behaviour_cloning(
        self, losses: dict[str, torch.Tensor], b: Batch | None, bc_loss
    ) -> dict[str, torch.Tensor]:
        """J(π) + w·J_BC when the batch holds demonstrations and ``algo.bc_weight`` > 0;
        ``bc_loss(mask)`` computes J_BC on the demonstration rows."""
        if b is None or b.demo is None or self.cfg.bc_weight <= 0:
            return losses
        losses["bc"] = bc_loss(b.demo)
        losses["policy"] = losses["policy"] + self.cfg.bc_weight * losses["bc"]
        return losses

    def _add_targets_and_alpha(self, init_alpha: float, extra: dict[str, nn.Module]) -> None:
        """What every SAC variant shares once its encoder, actor and critic exist: EMA target
        copies of encoder and critic, the module table for checkpoints, the device, α."""
        self.target_encoder = copy.deepcopy(self.encoder).requires_grad_(False)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.modules = {
            "actor": self.actor,  # includes the shared encoder
            "critic": self.critic,
            "target_encoder": self.target_encoder,
            "target_critic": self.target_critic,
            **extra,
        }
        for m in self.modules.values():
            m.to(self.device)
        self.log_alpha = torch.tensor(math.log(init_alpha), device=self.device, requires_grad=True)
        self.updates = 0

    def _descend(self, optimizer: str, loss: torch.Tensor) -> None:
        opt = self.optimizers[optimizer]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    def _follow_targets(self, tau: float) -> None:
        ema_update(self.target_encoder, self.encoder, tau)
        ema_update(self.target_critic, self.critic, tau)

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        raise NotImplementedError

    def state_dict(self) -> dict:
        return {
            "modules": {k: m.state_dict() for k, m in self.modules.items()},
            "optimizers": {k: o.state_dict() for k, o in self.optimizers.items()},
            "log_alpha": self.log_alpha.detach().cpu(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict) -> None:
        missing = set(self.modules) ^ set(state["modules"])
        if missing:
            raise ValueError(
                f"checkpoint holds networks {sorted(state['modules'])}, this agent has "
                f"{sorted(self.modules)}: it was written by another algorithm"
            )
        for k, m in self.modules.items():
            m.load_state_dict(state["modules"][k])
        # a policy exported to share (vasctk export format=run) holds no optimiser state
        for k, o in self.optimizers.items():
            if k in state["optimizers"]:
                o.load_state_dict(state["optimizers"][k])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.updates = int(state["updates"])
