"""Networks of the agents: the MLP heads, the feature-vector encoder and the choice of
encoder (the pixel networks are in [`vasctk.algos.pixels`][vasctk.algos.pixels]).

MLP heads of 2 × 512 as in the DSAC-AE paper (Table I); the continuous SAC heads follow
CleanRL (2 × 256).
"""

from __future__ import annotations

import logging
import math
from itertools import pairwise

import torch
from torch import nn

from .pixels import PixelEncoder

log = logging.getLogger(__name__)


def mlp(n_in: int, n_out: int, hidden: int, layers: int) -> nn.Sequential:
    dims = [n_in] + [hidden] * layers
    mods: list[nn.Module] = []
    for a, b in pairwise(dims):
        mods += [nn.Linear(a, b), nn.ReLU()]
    mods.append(nn.Linear(dims[-1], n_out))
    return nn.Sequential(*mods)


class RunningNorm(nn.Module):
    """z = clip((x − μ) / σ, ±clip) with μ, σ² running over every observation collected.

    The path-following features span stds from 0.02 (curvature, 1/mm) to 28 (bend energy);
    unscaled, the MLP sees mostly the large ones. The statistics are buffers, so they travel
    with the weights to the actor process and into checkpoints; they change only through
    ``update`` (the learner calls it with each collected batch), never by gradients.
    """

    def __init__(self, n_features: int, clip: float = 10.0, eps: float = 1e-8) -> None:
        super().__init__()
        self.clip, self.eps = clip, eps
        self.mean: torch.Tensor
        self.var: torch.Tensor
        self.count: torch.Tensor
        self.register_buffer("mean", torch.zeros(n_features))
        self.register_buffer("var", torch.ones(n_features))
        self.register_buffer("count", torch.zeros(()))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge a batch's mean and variance into the running ones (Chan et al.'s rule)."""
        x = x.reshape(-1, self.mean.shape[0]).double()
        n = x.shape[0]
        if n == 0:
            return
        b_mean, b_var = x.mean(0), x.var(0, unbiased=False)
        total = self.count.double() + n
        delta = b_mean - self.mean.double()
        mean = self.mean.double() + delta * n / total
        m2 = self.var.double() * self.count.double() + b_var * n
        m2 = m2 + delta.pow(2) * self.count.double() * n / total
        self.mean.copy_(mean.float())
        self.var.copy_((m2 / total).float())
        self.count.copy_(total.float())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = (x - self.mean) / torch.sqrt(self.var + self.eps)
        return z.clamp(-self.clip, self.clip)


class FlatEncoder(nn.Module):
    """Feature-vector observations (``obs=state``): no encoder to learn; with ``normalize``
    a [`RunningNorm`][vasctk.algos.networks.RunningNorm] scales each feature."""

    def __init__(self, n_features: int, normalize: bool = False) -> None:
        super().__init__()
        self.feature_dim: int = n_features
        self.normalizer = RunningNorm(n_features) if normalize else None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs.float()
        return self.normalizer(x) if self.normalizer is not None else x


def prepare(encoder: nn.Module, obs: torch.Tensor) -> torch.Tensor:
    """``obs`` as ``encoder`` reads it (``PixelEncoder.prepare``); feature vectors as
    they are."""
    return encoder.prepare(obs) if isinstance(encoder, PixelEncoder) else obs


def make_encoder(
    obs_shape: tuple[int, ...],
    channels: list[int],
    feature_dim: int,
    normalize: bool = False,
    precision: str = "fp32",
) -> PixelEncoder | FlatEncoder:
    """A pixel encoder for (C, H, W) images; for feature vectors the identity, or a running
    normaliser with ``normalize`` (images are binary and need none). ``precision`` applies to
    the pixel encoder only: the MLP heads are small and stay fp32."""
    if len(obs_shape) == 3:
        # the first layer takes as many channels as the observation has (obs.frames)
        return PixelEncoder(obs_shape[-1], [obs_shape[0], *channels], feature_dim, precision)
    return FlatEncoder(obs_shape[0], normalize)


class DiscreteActor(nn.Module):
    """Encoder + policy head: what the actor process holds (paper Sec. 2.3)."""

    def __init__(
        self, encoder: PixelEncoder | FlatEncoder, n_actions: int, hidden: int, layers: int
    ) -> None:
        super().__init__()
        self.encoder = encoder
        self.policy = mlp(encoder.feature_dim, n_actions, hidden, layers)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Logits of π(·|o)."""
        return self.policy(self.encoder(obs))


LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


class GaussianActor(nn.Module):
    """Encoder + tanh-Gaussian policy (CleanRL's SAC actor); actions in [-1, 1]^d."""

    def __init__(
        self, encoder: PixelEncoder | FlatEncoder, action_dim: int, hidden: int, layers: int
    ) -> None:
        super().__init__()
        self.encoder = encoder
        self.trunk = mlp(encoder.feature_dim, 2 * action_dim, hidden, layers)
        self.action_dim = action_dim

    def dist_params(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.trunk(h).chunk(2, dim=-1)
        log_std = torch.tanh(log_std)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (log_std + 1)
        return mean, log_std

    def sample(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Reparameterised ã = tanh(μ + σξ), log π(ã|s) with the tanh correction, tanh(μ)."""
        return self.sample_from(*self.dist_params(h))

    @staticmethod
    def sample_from(
        mean: torch.Tensor, log_std: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        a = torch.tanh(u)
        normal_logp = -0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)
        log_prob = (normal_logp - torch.log(1 - a.pow(2) + 1e-6)).sum(-1)
        return a, log_prob, torch.tanh(mean)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic action tanh(μ)."""
        mean, _ = self.dist_params(self.encoder(obs))
        return torch.tanh(mean)


class TwinQ(nn.Module):
    """Two Q heads on the same input. Discrete: h → Q(o, ·) ∈ R^|A|; continuous: [h, a] → Q."""

    def __init__(self, n_in: int, n_out: int, hidden: int, layers: int) -> None:
        super().__init__()
        self.q1 = mlp(n_in, n_out, hidden, layers)
        self.q2 = mlp(n_in, n_out, hidden, layers)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.q1(x), self.q2(x)
