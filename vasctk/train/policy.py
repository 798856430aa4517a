"""The actor's policy: what the collector runs (CPU, encoder + policy head only)."""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F
from tensordict.nn import TensorDictModule
from torch import nn

from ..algos import Agent, DiscreteSAC
from ..algos.networks import PixelEncoder, resolve_precision


class ExplorationPolicy(nn.Module):
    """Uniform random actions for the first ``random_steps`` (counted per actor process),
    then samples of π(·|o).

    Continuous random actions can be biased forward: with probability ``forward_bias`` the
    translation is made positive. Uniform translations make the wire oscillate in place and
    fill the buffer with useless transitions (thesis Sec. 3.7).
    """

    def __init__(
        self,
        actor: nn.Module,
        obs_ndim: int,
        n_actions: int | None,
        action_dim: int,
        random_steps: int,
        forward_bias: float = 0.0,
    ) -> None:
        super().__init__()
        self.actor = actor
        self.obs_ndim, self.n_actions, self.action_dim = obs_ndim, n_actions, action_dim
        self.random_steps, self.forward_bias = random_steps, forward_bias
        self.steps_taken = 0

    @torch.inference_mode()
    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        unbatched = observation.dim() == self.obs_ndim
        obs = observation.unsqueeze(0) if unbatched else observation
        if obs.dim() == 4:  # images: oneDNN's convolutions are fastest channels-last on CPU
            obs = obs.float().contiguous(memory_format=torch.channels_last)
        n = obs.shape[0]
        if self.steps_taken < self.random_steps:
            action = self._random(n)
        elif self.n_actions is not None:
            logits = self.actor(obs)
            # a sample of softmax(logits) by the Gumbel-max trick: argmax(logits - log E),
            # E ~ Exp(1); cheaper per call than building a Categorical
            idx = (logits - torch.empty_like(logits).exponential_().log()).argmax(-1)
            action = F.one_hot(idx, self.n_actions).to(torch.int64)
        else:
            h = self.actor.encoder(obs)
            action, _, _ = self.actor.sample(h)
        self.steps_taken += n
        return action[0] if unbatched else action

    def _random(self, n: int) -> torch.Tensor:
        if self.n_actions is not None:
            idx = torch.randint(self.n_actions, (n,))
            return F.one_hot(idx, self.n_actions).to(torch.int64)
        a = torch.rand(n, self.action_dim) * 2 - 1
        forward = torch.rand(n) < self.forward_bias
        a[:, 0] = torch.where(forward, a[:, 0].abs(), a[:, 0])
        return a


def make_collector_policy(
    agent: Agent, obs_ndim: int, random_steps: int, forward_bias: float = 0.0
) -> TensorDictModule:
    """A CPU copy of the agent's actor, wrapped for TorchRL collectors."""
    # weights stay in the standard layout: weight sync (Ray's among them) needs contiguous
    # tensors, and a channels-last input already takes oneDNN's faster path
    actor = copy.deepcopy(agent.actor).to("cpu").eval().requires_grad_(False)
    actor.to(memory_format=torch.contiguous_format)  # the learner's copy is channels-last
    for m in actor.modules():
        if isinstance(m, PixelEncoder):
            # one image at a time the oneDNN post-op path is the slower one (0.98 against
            # 0.86 ms at 140 px, one thread); it pays on the learner's batches
            m.fused = False
            # a learner on a GPU resolved `auto` for itself; the actor runs here
            m.precision = resolve_precision(agent.cfg.precision, torch.device("cpu"))
    if isinstance(agent, DiscreteSAC):
        module = ExplorationPolicy(actor, obs_ndim, agent.n_actions, 1, random_steps)
    else:
        module = ExplorationPolicy(
            actor, obs_ndim, None, agent.action_dim, random_steps, forward_bias
        )
    return TensorDictModule(module, in_keys=["observation"], out_keys=["action"])
