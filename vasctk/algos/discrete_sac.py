"""DSAC-AE and SAC-Discrete (Li et al., Sec. 2.2), losses written out as in the paper.

Notation: π(o) and Q(o) are |A|-vectors; expectations over actions are exact sums
(SAC-Discrete), no sampling. Twin Q heads with the elementwise minimum fight
over-estimation, as in SAC-Discrete.

Gradient routing (the point of SAC-AE): the encoder is trained by J(Q) (Eq. 1) and by the
reconstruction loss (Eq. 8), never by J(π) (Eq. 6): the policy reads a detached embedding.
The losses are computed here, not by TorchRL's ``DiscreteSACLoss``, because that class
deep-copies the modules handed to it, so an encoder shared by actor and critic would stop
being shared.
"""

from __future__ import annotations

import math
import typing
from typing import Literal

import torch
import torch.nn.functional as F
from torch import nn

from ..config.schema import DiscreteSACConfig
from .base import Agent, Batch, adam, masked_mean
from .networks import DiscreteActor, TwinQ, make_encoder, prepare
from .pixels import PixelDecoder, PixelEncoder, resolve_precision

CriticLoss = Literal["mse", "huber"]  # algo.critic_loss

# ----------------------------------------------------------------------------- the equations


def soft_value(
    pi: torch.Tensor, log_pi: torch.Tensor, q_target: torch.Tensor, alpha: torch.Tensor
) -> torch.Tensor:
    """Eq. 5: V(o) = π(o)ᵀ [Q̄(o) − α log π(o)]."""
    return (pi * (q_target - alpha * log_pi)).sum(-1)


def critic_loss(
    q_taken: tuple[torch.Tensor, torch.Tensor],
    reward: torch.Tensor,
    not_terminal: torch.Tensor,
    v_next: torch.Tensor,
    gamma: float | torch.Tensor,
    kind: CriticLoss = "mse",
) -> torch.Tensor:
    """Eq. 1 for each twin: E[(Q(o_t, a_t) − r_t − γ V(o_{t+1}))²], summed over the twins.

    ``gamma`` is γ, or γ^k per transition for k-step returns ([`returns`][vasctk.algos.returns]).
    ``kind="huber"`` replaces the square by the Huber loss (quadratic within 1 of the target,
    linear beyond), so the rare ±400 rewards do not dominate the critic's gradient.
    """
    y = reward + gamma * not_terminal * v_next
    first, second = (td_error_loss(q, y, kind) for q in q_taken)
    return first + second


def td_error_loss(q: torch.Tensor, y: torch.Tensor, kind: CriticLoss) -> torch.Tensor:
    """Mean squared (``mse``, the paper's) or Huber (``huber``) TD error."""
    match kind:
        case "mse":
            return F.mse_loss(q, y)
        case "huber":
            return F.smooth_l1_loss(q, y, beta=1.0)
    # a loss called directly, with a kind no config checked
    words = " or ".join(typing.get_args(CriticLoss))
    raise ValueError(f"algo.critic_loss={kind!r} is unknown: use {words}")


def policy_loss(
    pi: torch.Tensor, log_pi: torch.Tensor, q: torch.Tensor, alpha: torch.Tensor
) -> torch.Tensor:
    """Eq. 6: J(π) = E_o{ π(o)ᵀ [α log π(o) − Q(o)] }."""
    return (pi * (alpha * log_pi - q)).sum(-1).mean()


def alpha_loss(
    log_alpha: torch.Tensor, pi: torch.Tensor, log_pi: torch.Tensor, target_entropy: float
) -> torch.Tensor:
    """Eq. 7: J(α) = E_o{ −α π(o)ᵀ log π(o) − α H̄ } (π held fixed)."""
    alpha = log_alpha.exp()
    return (-alpha * (pi * log_pi).sum(-1) - alpha * target_entropy).mean()


def behaviour_cloning_loss(
    log_pi: torch.Tensor, demo_action: torch.Tensor, demo: torch.Tensor | None = None
) -> torch.Tensor:
    """J_BC = −E_demo[log π(a_demo | o)]: the demonstrator's actions made likely (one-hot
    ``demo_action``). Added to J(π) with weight ``algo.bc_weight``; not in the paper.
    ``demo`` marks the demonstration rows of a mixed batch: a weighted mean rather than
    indexing, which on a GPU would wait for the mask's count (a host sync per update)."""
    per_row = -(demo_action * log_pi).sum(-1)
    return per_row.mean() if demo is None else masked_mean(per_row, demo)


def focal_loss(logits: torch.Tensor, target: torch.Tensor, tau: float) -> torch.Tensor:
    """Eq. 8, per pixel: −o (1 − ô)^τ log ô − (1 − o) ô^τ log(1 − ô), with ô = σ(logits).

    The images are binary, so one of the two terms is zero at every pixel: with
    z = ±logits (+ where o = 1), p_t = σ(z) is the probability given to the observed value,
    q = 1 − p_t, and the loss is −q^τ log p_t. Averaged over pixels (the paper writes a sum),
    so its scale matches the paper's Fig. 6a and does not change with the image size.
    τ = 0 gives binary cross-entropy. ``target`` may be the uint8 observation itself.

    Its gradient is written out (``_FocalLoss``): autograd's version kept eleven
    tensors of the image's size and took a quarter of an update at Table I.
    """
    return _FocalLoss.apply(logits, target, float(tau))


class _FocalLoss(torch.autograd.Function):
    """−mean(q^τ log p_t) and its gradient in closed form. Written in u = −z = (1 − 2o) x
    (x the logits), so that q = σ(u) and −log p_t = softplus(u) are one pass each; with
    dq/du = q (1 − q):

        d/du [q^τ softplus(u)] = τ q^(τ−1) q (1 − q) softplus(u) + q^τ q
                               = q^τ (τ (1 − q) softplus(u) + q),

    and d/dx = (1 − 2o) d/du. The loss is a scalar, so the forward pass computes the
    gradient too and keeps only it; the backward pass scales it. Both run over chunks of
    about a megabyte, so each chunk's temporaries stay in the cache between the element-wise
    passes: 15 % off an fp32 update at Table I, 3 % in bf16 (one-off timing, 2026-12-18),
    and the same numbers as one pass over the whole batch."""

    CHUNK = 1 << 18  # elements a chunk

    @staticmethod
    def forward(ctx, logits: torch.Tensor, target: torch.Tensor, tau: float) -> torch.Tensor:
        layout = (
            torch.channels_last
            if logits.dim() == 4 and logits.is_contiguous(memory_format=torch.channels_last)
            else torch.contiguous_format
        )  # the decoder's: element-wise ops over mixed layouts ran 3x slower
        grad = torch.empty_like(logits)
        total = torch.zeros((), dtype=torch.float32, device=logits.device)
        per = max(1, _FocalLoss.CHUNK // max(1, logits[0].numel()))
        for s in range(0, logits.shape[0], per):
            x, o = logits[s : s + per], target[s : s + per]
            o = (o > 0.5) if o.is_floating_point() else o
            o = o.to(dtype=x.dtype, memory_format=layout)
            u = torch.addcmul(x, o, x, value=-2.0)
            q, neg_log_pt = torch.sigmoid(u), F.softplus(u)
            if tau == 0:  # d/du softplus(u) = q
                total += neg_log_pt.sum(dtype=torch.float32)
                du = q
            else:
                q_tau = q.pow(tau)
                total += torch.mul(q_tau, neg_log_pt).sum(dtype=torch.float32)
                du = torch.rsub(q, 1.0).mul_(neg_log_pt).mul_(tau).add_(q).mul_(q_tau)
            torch.addcmul(du, o, du, value=-2.0, out=grad[s : s + per])
        ctx.save_for_backward(grad)
        return (total / logits.numel()).to(logits.dtype)

    @staticmethod
    @torch.autograd.function.once_differentiable
    def backward(ctx, grad: torch.Tensor) -> tuple[torch.Tensor, None, None]:
        (grad_logits,) = ctx.saved_tensors
        return grad_logits.mul(grad / grad_logits.numel()), None, None


def cross_entropy_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy per pixel, the paper's comparison for Eq. 8 (Fig. 6, 7a)."""
    return F.binary_cross_entropy_with_logits(logits, target)


# ----------------------------------------------------------------------------- the agent


class DiscreteSAC(Agent):
    """``algo=dsac_ae`` (with decoder and reconstruction loss) or ``algo=sac_discrete``."""

    cfg: DiscreteSACConfig
    actor: DiscreteActor

    def __init__(
        self,
        cfg: DiscreteSACConfig,
        obs_shape: tuple[int, ...],
        n_actions: int,
        device: torch.device,
    ) -> None:
        self.name, self.cfg, self.device = cfg.name, cfg, device
        self.n_actions = n_actions
        self.encoder = encoder = make_encoder(
            obs_shape,
            cfg.conv_channels,
            cfg.feature_dim,
            cfg.normalize_obs,
            resolve_precision(cfg.precision, device),
        )
        self.actor = DiscreteActor(encoder, n_actions, cfg.hidden_units, cfg.hidden_layers)
        self.critic = TwinQ(encoder.feature_dim, n_actions, cfg.hidden_units, cfg.hidden_layers)
        self.decoder: PixelDecoder | None = None
        if cfg.aux_loss != "none":
            # it reconstructs every channel the observation has (obs.frames)
            channels = [*cfg.deconv_channels, obs_shape[0]]
            assert isinstance(encoder, PixelEncoder), f"algo={cfg.name} decodes images"
            self.decoder = PixelDecoder(encoder, channels)
        decoder: dict[str, nn.Module] = {}
        if self.decoder is not None:
            decoder["decoder"] = self.decoder
        self._add_targets_and_alpha(cfg.init_alpha, decoder)
        self.target_entropy = cfg.target_entropy_ratio * math.log(n_actions)
        # Adam per parameter group = one Adam per network with its own learning rate
        groups = [
            {"params": self.critic.parameters(), "lr": cfg.lr_critic},
            {"params": list(encoder.parameters()), "lr": cfg.lr_encoder},
        ]
        if self.decoder is not None:
            groups.append({"params": self.decoder.parameters(), "lr": cfg.lr_decoder})
        self.optimizers = {
            "critic": adam(groups),
            # only the policy head: J(π) never moves the encoder
            "actor": adam(self.actor.policy.parameters(), lr=cfg.lr_actor),
            "alpha": adam([self.log_alpha], lr=cfg.lr_alpha),
        }

    # the two halves of one update, apart so tests can follow each gradient

    def critic_losses(self, b: Batch) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """J(Q) and the reconstruction loss; returns them and the embedding h(o_t)."""
        alpha = self.alpha.detach()
        h = self.encoder(b.obs)  # critic path: gradients reach the encoder
        with torch.no_grad():
            next_obs = prepare(self.encoder, b.next_obs)  # cast once for both encoders
            logits_next = self.actor.policy(self.encoder(next_obs))
            pi_next, log_pi_next = logits_next.softmax(-1), logits_next.log_softmax(-1)
            q1_t, q2_t = self.target_critic(self.target_encoder(next_obs))
            v_next = soft_value(pi_next, log_pi_next, torch.min(q1_t, q2_t), alpha)
        a = b.action.argmax(-1, keepdim=True)
        q1, q2 = self.critic(h)
        taken = (q1.gather(-1, a).squeeze(-1), q2.gather(-1, a).squeeze(-1))
        reward = self.cfg.reward_scale * b.reward
        gamma = b.discount if b.discount is not None else self.cfg.gamma
        losses = {
            "critic": critic_loss(
                taken, reward, b.not_terminal, v_next, gamma, self.cfg.critic_loss
            )
        }
        losses["q_mean"] = taken[0].detach().mean()
        if self.decoder is not None:
            losses["reconstruction"] = self.reconstruction_loss(h, b.obs)
        return losses, h

    def actor_losses(self, h: torch.Tensor, b: Batch | None = None) -> dict[str, torch.Tensor]:
        """J(π) on the detached embedding, and J(α); with demonstrations in the batch and
        ``algo.bc_weight`` > 0, J(π) + w·J_BC."""
        h = h.detach()  # policy path: J(π) must not reach the encoder (paper Sec. 2.2)
        logits = self.actor.policy(h)
        pi, log_pi = logits.softmax(-1), logits.log_softmax(-1)
        with torch.no_grad():
            q1, q2 = self.critic(h)
        out = {
            "policy": policy_loss(pi, log_pi, torch.min(q1, q2), self.alpha.detach()),
            "alpha_loss": alpha_loss(
                self.log_alpha, pi.detach(), log_pi.detach(), self.target_entropy
            ),
            "entropy": -(pi * log_pi).sum(-1).mean().detach(),
        }
        if b is None:
            return out
        return self._with_behaviour_cloning(
            out, b, lambda demo: behaviour_cloning_loss(log_pi, b.action.float(), demo)
        )

    def reconstruction_loss(self, h: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """Eq. 8 (``aux_loss=focal``) or binary cross-entropy of the decoded embedding."""
        assert self.decoder is not None, f"algo={self.name} has no decoder"
        logits = self.decoder(h)
        if self.cfg.aux_loss == "focal":
            return focal_loss(logits, obs, self.cfg.focal_tau)
        return cross_entropy_loss(logits, obs.float())

    def update(self, b: Batch) -> dict[str, torch.Tensor]:
        losses, h = self.critic_losses(b)
        total = losses["critic"]
        if "reconstruction" in losses:
            total = total + self.cfg.aux_weight * losses["reconstruction"]
        if self.cfg.bc_trains_encoder and b.demo is not None:
            # J_BC through the encoder: the demonstrator's choices shape the embedding, as the
            # images do through Eq. 8. The policy head's gradients from this pass are cleared
            # before its own step, which reads the detached embedding as always.
            log_pi_all = self.actor.policy(h).log_softmax(-1)
            losses["bc_encoder"] = behaviour_cloning_loss(log_pi_all, b.action.float(), b.demo)
            total = total + self.cfg.bc_weight * losses["bc_encoder"]
        self._descend("critic", total)
        a_losses = self.actor_losses(h, b)
        self._descend("actor", a_losses["policy"])
        self._descend("alpha", a_losses["alpha_loss"])
        self._follow_targets(self.cfg.target_ema)
        self.updates += 1
        return {
            **{k: v.detach() for k, v in {**losses, **a_losses}.items()},
            "alpha": self.alpha.detach(),
        }

    def pretrain_autoencoder(self, obs: torch.Tensor) -> float:
        """One step of the reconstruction loss alone (encoder + decoder), e.g. on recorded
        frames before online training. Uses the critic optimiser's encoder/decoder groups."""
        if self.decoder is None:
            raise ValueError(f"algo={self.name} has no decoder to pre-train")
        loss = self.reconstruction_loss(self.encoder(obs), obs)
        self._descend("critic", loss)
        return float(loss.detach())

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        logits = self.actor(obs.to(self.device))
        if deterministic:
            return logits.argmax(-1)
        return torch.distributions.Categorical(logits=logits).sample()
