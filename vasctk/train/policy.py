"""The actor's policy: what the collector runs (CPU, encoder + policy head only)."""

from __future__ import annotations

import copy
import logging
import typing

import torch
import torch.nn.functional as F
from tensordict.nn import TensorDictModule
from torch import nn

from ..algos import Agent, ContinuousSAC, DiscreteSAC
from ..algos.networks import GaussianActor
from ..algos.pixels import PixelEncoder, resolve_precision
from .actor_runtime import GaussianParams, OnnxRuntimeForward, resolve_actor_runtime

log = logging.getLogger(__name__)


def _weights_loaded(actor: nn.Module, incompatible_keys) -> None:
    """A state dict was loaded into the actor: its ONNX Runtime session is stale. The
    version travels with the weights to actor processes (it is a buffer, so
    ``TensorDict.from_module`` carries it), where ``ExplorationPolicy`` compares it."""
    version = actor.get_buffer("weights_version")
    version += 1


class ExplorationPolicy(nn.Module):
    """Uniform random actions for the first ``random_steps`` (counted per actor process),
    then samples of π(·|o).

    Continuous random actions can be biased forward: with probability ``forward_bias`` the
    translation is made positive. Uniform translations make the wire oscillate in place and
    fill the buffer with useless transitions (thesis Sec. 3.7).

    ``runtime="onnxruntime"`` computes π's logits (or μ, log σ) through ONNX Runtime
    (train/actor_runtime.py), exported when the first observation arrives in the process
    that acts; sampling stays in torch either way.
    """

    def __init__(
        self,
        actor: nn.Module,
        obs_ndim: int,
        n_actions: int | None,
        action_dim: int,
        random_steps: int,
        forward_bias: float = 0.0,
        runtime: str = "torch",
        fall_back: bool = False,
    ) -> None:
        super().__init__()
        self.actor = actor
        self.obs_ndim, self.n_actions, self.action_dim = obs_ndim, n_actions, action_dim
        self.random_steps, self.forward_bias = random_steps, forward_bias
        self.steps_taken = 0
        self.runtime = runtime
        self.fall_back = fall_back  # to torch, where the ONNX export fails (runtime auto)
        # not in the actor's state dict (checkpoints and the learner's actor lack it)
        actor.register_buffer("weights_version", torch.zeros((), dtype=torch.int64), False)
        actor.register_load_state_dict_post_hook(_weights_loaded)
        self._fast: OnnxRuntimeForward | None = None  # built in the acting process
        self._fast_version = -1

    def __getstate__(self) -> dict:
        # an ONNX Runtime session does not pickle; the process that acts builds its own
        return {**super().__getstate__(), "_fast": None, "_fast_version": -1}

    def _fast_forward(self, obs: torch.Tensor) -> OnnxRuntimeForward | None:
        """The ONNX Runtime forward pass, rebuilt if the weights changed since; None where
        the export failed and ``fall_back`` allows torch to act instead (one warning)."""
        version = int(self.actor.get_buffer("weights_version"))
        if self._fast is not None and self._fast_version == version:
            return self._fast
        try:
            if self._fast is None:
                target = (
                    self.actor
                    if self.n_actions is not None
                    else GaussianParams(typing.cast(GaussianActor, self.actor))
                )
                with torch.inference_mode(False):  # tracing for the export needs autograd's
                    self._fast = OnnxRuntimeForward(target, obs[:1].float().clone())
            else:
                self._fast.refresh()
        except Exception as e:  # an actor the exporter cannot trace still acts, in torch
            if not self.fall_back:
                raise
            log.warning("the actor runs in torch: its ONNX export failed (%s)", e)
            self.runtime, self._fast = "torch", None
            return None
        self._fast_version = version
        return self._fast

    def _policy_outputs(self, obs: torch.Tensor):
        """π's logits, or (μ, log σ): through ONNX Runtime where it acts, else in torch."""
        fast = self._fast_forward(obs) if self.runtime == "onnxruntime" else None
        if fast is not None:
            return fast(obs)
        if self.n_actions is not None:
            return self.actor(obs)
        actor = typing.cast(GaussianActor, self.actor)
        return actor.dist_params(actor.encoder(obs))

    @torch.inference_mode()
    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        unbatched = observation.dim() == self.obs_ndim
        obs = observation.unsqueeze(0) if unbatched else observation
        if obs.dim() == 4 and self.runtime == "torch":
            # images: oneDNN's convolutions are fastest channels-last on CPU
            obs = obs.float().contiguous(memory_format=torch.channels_last)
        n = obs.shape[0]
        if self.steps_taken < self.random_steps:
            action = self._random(n)
        elif self.n_actions is not None:
            logits = self._policy_outputs(obs)
            # a sample of softmax(logits) by the Gumbel-max trick: argmax(logits - log E),
            # E ~ Exp(1); cheaper per call than building a Categorical
            idx = (logits - torch.empty_like(logits).exponential_().log()).argmax(-1)
            action = F.one_hot(idx, self.n_actions).to(torch.int64)
        else:
            actor = typing.cast(GaussianActor, self.actor)
            action, _, _ = actor.sample_from(*self._policy_outputs(obs))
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
    agent: Agent,
    obs_ndim: int,
    random_steps: int,
    forward_bias: float = 0.0,
    runtime: str = "auto",
) -> TensorDictModule:
    """A CPU copy of the agent's actor, wrapped for TorchRL collectors; ``runtime`` is
    ``train.actor_runtime`` (auto: ONNX Runtime for images where it is installed)."""
    fall_back, runtime = runtime == "auto", resolve_actor_runtime(runtime, images=obs_ndim == 3)
    # weights stay in the standard layout: weight sync (Ray's among them) needs contiguous
    # tensors, and a channels-last input already takes oneDNN's faster path
    actor = copy.deepcopy(agent.actor).to("cpu").eval().requires_grad_(False)
    # the learner's copy is channels-last (Module.to takes a memory format; its stubs do not)
    actor.to(memory_format=torch.contiguous_format)  # type: ignore[call-overload]
    for m in actor.modules():
        if isinstance(m, PixelEncoder):
            # one image at a time the oneDNN post-op path is the slower one (0.98 against
            # 0.86 ms at 140 px, one thread); it pays on the learner's batches
            m.fused = False
            # a learner on a GPU resolved `auto` for itself; the actor runs here
            m.precision = resolve_precision(agent.cfg.precision, torch.device("cpu"))
    if isinstance(agent, DiscreteSAC):
        module = ExplorationPolicy(
            actor, obs_ndim, agent.n_actions, 1, random_steps, runtime=runtime, fall_back=fall_back
        )
    else:
        assert isinstance(agent, ContinuousSAC)
        module = ExplorationPolicy(
            actor, obs_ndim, None, agent.action_dim, random_steps, forward_bias, runtime, fall_back
        )
    return TensorDictModule(module, in_keys=["observation"], out_keys=["action"])
