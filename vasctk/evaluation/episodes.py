"""Run a policy for whole episodes on the numpy env and measure each one.

``progress`` counts from where the episode started: the tip starts 10-15 px along the
correct path, so the literal "furthest point ÷ path length" (kept as ``path_fraction``)
would credit a policy that only retracts with about a quarter of the path. ``progress`` is
(furthest − start) ÷ (length − start), and 1 on success (success is declared 5 px before
the path's end).

Used by periodic evaluation during training and by ``vasctk eval``; any callable
``obs -> action`` is a policy here, so scripted policies are measured by the same code.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..env.multi import Env
from .policies import start_episode


@dataclass
class EpisodeRecord:
    seed: int
    success: bool
    progress: float  # share of the correct path from the start to the target covered
    path_fraction: float  # furthest point reached on the correct path ÷ its length
    steps: int
    total_reward: float
    reward_per_step: float
    wall_time: float
    max_force: float
    mean_force: float
    safety_violations: int  # steps with the force over the safe threshold
    wrong_branch_entries: int
    tip_path_length: float  # mm
    bend_energy: float  # mean Σψ² over the episode's steps
    terminated: bool
    truncated: bool
    action_agreement: float = float("nan")  # backend=replay: share of recorded actions matched
    # steps in which the simulated robot was held at a wall (backend.wire.wall_limit_mm)
    wall_holds: int = 0


def run_episode(
    env: Env,
    policy: Callable[[np.ndarray], object],
    seed: int,
    video=None,
) -> EpisodeRecord:
    """One episode; ``video`` (an [`EpisodeVideo`][vasctk.evaluation.video.EpisodeVideo]) records
    it. Safety violations are the steps over the force threshold the env's termination reads
    (``env.force_threshold``)."""
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed)
    start_episode(policy, env)
    if video is not None:
        video.add(0)
    tip = np.array([info["tip_x"], info["tip_y"]])
    on_path = bool(info["on_path"])
    start = float(info["progress"])  # the episode starts 10-15 px along the path
    total, steps, path_len, wrong, holds = 0.0, 0, 0.0, 0, 0
    forces, bends, agree = [], [], []
    while True:
        res = env.step(policy(obs))
        obs, i = res.observation, res.info
        total += res.reward
        steps += 1
        if video is not None:
            video.add(steps, res.reward)
        new_tip = np.array([i["tip_x"], i["tip_y"]])
        path_len += float(np.linalg.norm(new_tip - tip))
        tip = new_tip
        if on_path and not i["on_path"] and i["in_model"]:
            wrong += 1
        on_path = bool(i["on_path"])
        forces.append(i["force"])
        bends.append(i["bend_energy"])
        holds += "wall_held" in i
        if "replay_agree" in i:
            agree.append(i["replay_agree"])
        if res.terminated or res.truncated:
            break
    f = np.asarray(forces)
    return EpisodeRecord(
        seed=seed,
        success=bool(i["success"]),
        progress=1.0 if i["success"] else max(0.0, (i["progress"] - start) / (1.0 - start)),
        path_fraction=float(i["progress"]),
        steps=steps,
        total_reward=total,
        reward_per_step=total / steps,
        wall_time=time.perf_counter() - t0,
        max_force=float(f.max()),
        mean_force=float(f.mean()),
        safety_violations=int((f > env.termination.force_threshold).sum()),
        wrong_branch_entries=wrong,
        tip_path_length=path_len,
        bend_energy=float(np.mean(bends)),
        terminated=res.terminated,
        truncated=res.truncated,
        action_agreement=float(np.mean(agree)) if agree else float("nan"),
        wall_holds=holds,
    )


def run_episodes(
    env: Env,
    policy: Callable[[np.ndarray], object],
    seeds: list[int],
) -> pd.DataFrame:
    return pd.DataFrame([asdict(run_episode(env, policy, s)) for s in seeds])


# the per-episode columns that summaries average (success as a rate)
METRICS = [
    "success",
    "progress",
    "path_fraction",
    "steps",
    "total_reward",
    "reward_per_step",
    "max_force",
    "mean_force",
    "safety_violations",
    "wrong_branch_entries",
    "wall_holds",
    "tip_path_length",
    "bend_energy",
    "wall_time",
    "action_agreement",
]


def summarize(episodes: pd.DataFrame) -> dict[str, float]:
    """Means of the per-episode metrics (success as ``success_rate``), plus the count;
    metrics a backend does not have (all NaN, e.g. action agreement off replay) are left out."""
    out = {"success_rate": float(episodes["success"].mean()), "episodes": float(len(episodes))}
    for col in METRICS[1:]:
        if col not in episodes:  # a table written before the metric existed
            continue
        v = episodes[col].astype(float)
        if v.notna().any():
            out[col] = float(v.mean())
    return out
