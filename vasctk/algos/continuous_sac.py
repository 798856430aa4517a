"""Continuous SAC as in the thesis (Sec. 2.2, Table 3.5), after CleanRL's ``sac_continuous``.

Twin critics Q(s, a) and a tanh-Gaussian actor; the temperature is tuned to a target entropy;
the actor and α are updated every ``policy_every`` critic updates; target critics follow by
Polyak averaging with τ = 0.005. With ``obs=image`` a pixel encoder feeds both and follows the
DSAC-AE gradient rule: trained by the critic loss, read detached by the actor.
"""

from __future__ import annotations

import torch

from ..config.schema import ContinuousSACConfig
from .base import Agent, Batch, adam, masked_mean
from .discrete_sac import CriticLoss, td_error_loss
from .networks import GaussianActor, TwinQ, make_encoder
from .pixels import resolve_precision

# ----------------------------------------------------------------------------- the equations


def td_target(
    reward: torch.Tensor,
    not_terminal: torch.Tensor,
    q_next_min: torch.Tensor,
    log_pi_next: torch.Tensor,
    alpha: torch.Tensor,
    gamma: float | torch.Tensor,
) -> torch.Tensor:
    """Eq. 2.10: y = r + γ (1 − d) (min_j Q̄_j(s', ã') − α log π(ã'|s')), ã' ~ π(·|s').

    ``gamma`` is γ, or γ^k per transition for k-step returns ([`returns`][vasctk.algos.returns])."""
    return reward + gamma * not_terminal * (q_next_min - alpha * log_pi_next)


def critic_loss(
    q: tuple[torch.Tensor, torch.Tensor], y: torch.Tensor, kind: CriticLoss = "mse"
) -> torch.Tensor:
    """Eq. 2.9: Σ_i mean_B (Q_θi(s, a) − y)²; ``kind="huber"``: the Huber loss instead."""
    first, second = (td_error_loss(qi, y, kind) for qi in q)
    return first + second


def actor_loss(log_pi: torch.Tensor, q_min: torch.Tensor, alpha: torch.Tensor) -> torch.Tensor:
    """Eq. 2.12: mean_B [α log π(ã|s) − min_j Q_θj(s, ã)], ã reparameterised."""
    return (alpha * log_pi - q_min).mean()


def behaviour_cloning_loss(
    mean_action: torch.Tensor, demo_action: torch.Tensor, demo: torch.Tensor | None = None
) -> torch.Tensor:
    """J_BC = E_demo ||tanh μ(s) − a_demo||² (as in TD3+BC); added to J(π) with weight
    ``algo.bc_weight``. Not in the thesis. ``demo`` marks the demonstration rows of a mixed
    batch (a weighted mean: no host sync on a GPU, unlike indexing by the mask)."""
    per_row = (mean_action - demo_action).pow(2).sum(-1)
    return per_row.mean() if demo is None else masked_mean(per_row, demo)


def temperature_loss(
    log_alpha: torch.Tensor, log_pi: torch.Tensor, target_entropy: float
) -> torch.Tensor:
    """Eq. 2.7: mean_B [−α log π(ã|s) − α H̄] (log π held fixed)."""
    alpha = log_alpha.exp()
    return (-alpha * log_pi - alpha * target_entropy).mean()


# ----------------------------------------------------------------------------- the agent


class ContinuousSAC(Agent):
    """``algo=sac``: actions in [-1, 1]^d, scaled to robot commands by ``action=continuous``."""

    cfg: ContinuousSACConfig
    actor: GaussianActor

    def __init__(
        self,
        cfg: ContinuousSACConfig,
        obs_shape: tuple[int, ...],
        action_dim: int,
        device: torch.device,
    ) -> None:
        self.name, self.cfg, self.device = cfg.name, cfg, device
        self.action_dim = action_dim
        self.encoder = encoder = make_encoder(
            obs_shape,
            cfg.conv_channels,
            cfg.feature_dim,
            cfg.normalize_obs,
            resolve_precision(cfg.precision, device),
        )
        self.actor = GaussianActor(encoder, action_dim, cfg.hidden_units, cfg.hidden_layers)
        n_in = encoder.feature_dim + action_dim
        self.critic = TwinQ(n_in, 1, cfg.hidden_units, cfg.hidden_layers)
        self._add_targets_and_alpha(cfg.init_alpha, {})
        self.target_entropy = (
            -float(action_dim) if cfg.target_entropy is None else float(cfg.target_entropy)
        )
        groups = [{"params": self.critic.parameters(), "lr": cfg.lr_critic}]
        enc_params = list(encoder.parameters())
        if enc_params:
            groups.append({"params": enc_params, "lr": cfg.lr_encoder})
        self.optimizers = {
            "critic": adam(groups),
            "actor": adam(self.actor.trunk.parameters(), lr=cfg.lr_actor),
            "alpha": adam([self.log_alpha], lr=cfg.lr_alpha),
        }

    def critic_losses(self, b: Batch) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        alpha = self.alpha.detach()
        h = self.encoder(b.obs)
        with torch.no_grad():
            a_next, log_pi_next, _ = self.actor.sample(self.encoder(b.next_obs))
            x_next = torch.cat([self.target_encoder(b.next_obs), a_next], -1)
            q1_t, q2_t = self.target_critic(x_next)
            q_next = torch.min(q1_t, q2_t).squeeze(-1)
            gamma = b.discount if b.discount is not None else self.cfg.gamma
            reward = self.cfg.reward_scale * b.reward
            y = td_target(reward, b.not_terminal, q_next, log_pi_next, alpha, gamma)
        q1, q2 = self.critic(torch.cat([h, b.action.float()], -1))
        q = (q1.squeeze(-1), q2.squeeze(-1))
        loss = critic_loss(q, y, self.cfg.critic_loss)
        return {"critic": loss, "q_mean": q[0].detach().mean()}, h

    def actor_losses(self, h: torch.Tensor, b: Batch | None = None) -> dict[str, torch.Tensor]:
        h = h.detach()  # the actor never trains the encoder
        a, log_pi, mean_action = self.actor.sample(h)
        q1, q2 = self.critic(torch.cat([h, a], -1))
        out = {
            "policy": actor_loss(log_pi, torch.min(q1, q2).squeeze(-1), self.alpha.detach()),
            "alpha_loss": temperature_loss(self.log_alpha, log_pi.detach(), self.target_entropy),
            "entropy": -log_pi.detach().mean(),
        }
        if b is None:
            return out
        return self._with_behaviour_cloning(
            out, b, lambda demo: behaviour_cloning_loss(mean_action, b.action.float(), demo)
        )

    def update(self, b: Batch) -> dict[str, torch.Tensor]:
        losses, h = self.critic_losses(b)
        self._descend("critic", losses["critic"])
        out = {k: v.detach() for k, v in losses.items()}
        # delayed actor and temperature updates (thesis Table 3.5: every other step)
        if self.updates % self.cfg.policy_every == 0:
            a_losses = self.actor_losses(h, b)
            self._descend("actor", a_losses["policy"])
            self._descend("alpha", a_losses["alpha_loss"])
            out.update({k: v.detach() for k, v in a_losses.items()})
        self._follow_targets(self.cfg.target_ema)
        self.updates += 1
        out["alpha"] = self.alpha.detach()
        return out

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        h = self.encoder(obs.to(self.device))
        a, _, mean_action = self.actor.sample(h)
        return mean_action if deterministic else a
