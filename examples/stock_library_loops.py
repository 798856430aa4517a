"""vasctk's environment in loops you already have: TorchRL's `GymEnv` and `SerialEnv`, and
Stable-Baselines3's PPO with its stock `CnnPolicy`.

    python examples/stock_library_loops.py --out outputs/examples/stock

`import vasctk` registers the Gymnasium id `vasctk/GuidewireNav-v0`; its `cfg` is
any config `vasctk` composes (`api.compose([...])`), and `pixel_max=255` gives the 8-bit
images SB3 and most pixel pipelines expect (vasctk's own learners take 0/1 images).
SB3 is optional (`pip install stable-baselines3`); without it that part is skipped.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import gymnasium as gym
import numpy as np

from vasctk import ENV_ID, api

log = logging.getLogger("example")


def torchrl_rollout(cfg, steps: int) -> dict[str, float]:
    """Two environments stepped together by TorchRL, random actions from the action spec."""
    from torchrl.envs import GymEnv, SerialEnv

    envs = SerialEnv(2, lambda: GymEnv(ENV_ID, cfg=cfg))
    try:
        rollout = envs.rollout(steps, break_when_any_done=False)
    finally:
        envs.close()
    pixels = rollout["observation"]
    return {
        "frames": float(pixels.shape[0] * pixels.shape[1]),
        "reward": float(rollout["next", "reward"].sum()),
        "episodes_ended": float(rollout["next", "done"].sum()),
    }


def sb3_ppo(cfg, steps: int, out: Path) -> float | None:
    """PPO with the stock CnnPolicy (NatureCNN) on 0-255 images; mean return of 3 episodes."""
    try:
        from stable_baselines3 import PPO
    except ImportError:
        log.info("stable-baselines3 is not installed: skipping PPO")
        return None
    env = gym.make(ENV_ID, cfg=cfg, pixel_max=255)
    model = PPO("CnnPolicy", env, n_steps=min(steps, 256), batch_size=64, seed=0, verbose=0)
    model.learn(total_timesteps=steps)
    model.save(out / "ppo_cnn")
    returns = []
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        done, total = False, 0.0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(int(action))
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    env.close()
    return float(np.mean(returns))


def main(out: Path, steps: int) -> dict[str, float | None]:
    out.mkdir(parents=True, exist_ok=True)
    cfg = api.compose(["phantom=fork", "obs.image_size=64", "env.max_steps=100"])
    result: dict[str, float | None] = dict(torchrl_rollout(cfg, 50))
    log.info("TorchRL SerialEnv rollout: %s", result)
    result["ppo_mean_return"] = sb3_ppo(cfg, steps, out)
    log.info("SB3 PPO (CnnPolicy, %d steps): mean return %s", steps, result["ppo_mean_return"])
    return result


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/examples/stock"),
        help="the folder it writes into (default: %(default)s)",
    )
    parser.add_argument(
        "--steps", type=int, default=2048, help="environment steps to run (default: %(default)s)"
    )
    args = parser.parse_args()
    main(args.out, args.steps)
