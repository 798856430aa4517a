"""Drive the env with a simple policy: a look at the simulated world (`vasctk rollout`)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd
from tqdm import tqdm

from .env.make import make_env
from .evaluation.policies import scripted, start_episode
from .phantoms.render import show_phantom

if TYPE_CHECKING:
    from .config.schema import Config

log = logging.getLogger(__name__)


def run_rollout(cfg: Config, out_dir: Path, policy: str, episodes: int) -> pd.DataFrame:
    """Run ``episodes`` episodes of the scripted ``policy``; writes rollout.csv and a
    trajectory PNG."""
    env = make_env(cfg)
    act = scripted(policy, cfg.action.kind == "discrete", seed=cfg.seed)
    rows = []
    total = episodes * cfg.env.max_steps
    with tqdm(total=total, desc="rollout", unit="step", leave=False) as bar:
        for ep in range(episodes):
            obs, _ = env.reset(seed=cfg.seed + ep)
            start_episode(act, env)
            ep_return, steps = 0.0, 0
            while True:
                res = env.step(act(obs))
                obs = res.observation
                ep_return += res.reward
                steps += 1
                bar.update(1)
                if res.terminated or res.truncated:
                    break
            bar.update(cfg.env.max_steps - steps)
            rows.append(
                {
                    "episode": ep,
                    "steps": steps,
                    "return": ep_return,
                    "success": res.info["success"],
                    "progress": res.info["progress"],
                    "terminated": res.terminated,
                    "truncated": res.truncated,
                    "max_force": res.info["force"],
                }
            )
            bar.set_postfix(ret=f"{ep_return:.0f}", prog=f"{res.info['progress']:.2f}")
    df = pd.DataFrame(rows)
    out_dir.mkdir(parents=True, exist_ok=True)
    df.to_csv(out_dir / "rollout.csv", index=False)
    png = show_phantom(
        env.phantom,
        out_dir / "rollout.png",
        target_index=cfg.phantom.target,
        wire_xy=env.telemetry.wire_points,
        title=f"{env.phantom.name}: last episode, wire at its end",
    )
    log.info(
        "%d episodes: return %.1f ± %.1f, progress %.2f, success %d -> %s, %s",
        len(df),
        df["return"].mean(),
        df["return"].std(ddof=0),
        df["progress"].mean(),
        int(df["success"].sum()),
        out_dir / "rollout.csv",
        png,
    )
    env.close()
    return df
