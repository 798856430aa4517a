"""Policies for evaluation: a trained agent, or scripted ones whose outcome is known."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import torch

from ..algos import Agent
from ..env.make import make_env
from ..env.spaces import BACKWARD, FORWARD, ROTATION_OFFSET
from .expert import ExpertPolicy

if TYPE_CHECKING:
    from ..config.schema import Config

Policy = Callable[[np.ndarray], object]
SCRIPTED = ("forward", "backward", "random", "forward_turning", "expert")


def scripted(name: str, discrete: bool, seed: int = 0) -> Policy:
    """``forward``: insert straight; ``backward``: retract; ``random``: uniform actions;
    ``forward_turning``: insert while turning slowly (sweeps the tip's heading); ``expert``:
    steers along the correct path with privileged knowledge of it
    ([`ExpertPolicy`][vasctk.evaluation.expert.ExpertPolicy])."""
    rng = np.random.default_rng(seed)
    if name == "expert":
        return ExpertPolicy()
    if name == "forward":
        return (lambda obs: FORWARD) if discrete else (lambda obs: np.array([1.0, 0.0]))
    if name == "backward":
        return (lambda obs: BACKWARD) if discrete else (lambda obs: np.array([-1.0, 0.0]))
    if name == "forward_turning":
        turning = FORWARD + ROTATION_OFFSET[(1, False)]  # forward, CCW slow
        return (lambda obs: turning) if discrete else (lambda obs: np.array([1.0, 0.3]))
    if name == "random":
        if discrete:
            return lambda obs: int(rng.integers(10))
        return lambda obs: rng.uniform(-1.0, 1.0, size=2)
    raise ValueError(f"policy '{name}' is unknown: use one of {', '.join(SCRIPTED)}")


def start_episode(policy: Policy, env) -> None:
    """Tell a policy that reads the env itself (the expert) which env, at each episode start."""
    bind = getattr(policy, "bind", None)
    if bind is not None:
        bind(env)


def agent_policy(agent: Agent, discrete: bool, stochastic: bool = False) -> Policy:
    """The agent's actor: argmax / mean action, or a sample with ``stochastic``."""

    def act(obs: np.ndarray):
        a = agent.act(torch.as_tensor(obs).unsqueeze(0), deterministic=not stochastic)[0]
        return int(a) if discrete else a.cpu().numpy()

    return act


def sample_observations(cfg: Config, n: int, seed: int = 0, policy: str = "random") -> np.ndarray:
    """``n`` observations along episodes of a scripted policy (a new episode when one ends):
    realistic inputs for checking an exported actor or showing reconstructions."""
    env = make_env(cfg)
    act = scripted(policy, cfg.action.kind == "discrete", seed=seed)
    obs, _ = env.reset(seed=seed)
    start_episode(act, env)
    out = [obs]
    while len(out) < n:
        res = env.step(act(obs))
        obs = res.observation
        if res.terminated or res.truncated:
            obs, _ = env.reset(seed=seed + len(out))
            start_episode(act, env)
        out.append(obs)
    env.close()
    return np.stack(out)
