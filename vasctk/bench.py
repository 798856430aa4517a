"""`make bench`: env steps/s (obs=image, obs=state) and the cost of one rendered observation.

Medians of repeated runs in one process; results go to outputs/bench.json.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np

from .config.compose import compose
from .env.core import make_env

log = logging.getLogger("vasctk.bench")


def env_steps_per_second(overrides: list[str], steps: int = 300, repeats: int = 3) -> float:
    env = make_env(compose(overrides))
    rng = np.random.default_rng(0)
    rates = []
    for r in range(repeats):
        env.reset(seed=r)
        t0 = time.perf_counter()
        for _ in range(steps):
            res = env.step(int(rng.integers(10)))
            if res.terminated or res.truncated:
                env.reset()
        rates.append(steps / (time.perf_counter() - t0))
    env.close()
    return float(np.median(rates))


def render_ms(n: int = 2000) -> float:
    env = make_env(compose(["obs=image"]))
    env.reset(seed=0)
    tel, info = env.telemetry, env._info
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        env.observe(tel, info, np.zeros(2))
        times.append(time.perf_counter() - t0)
    env.close()
    return float(np.median(times) * 1e3)


def main() -> None:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    import torch

    torch.set_num_threads(1)
    results = {
        "env_steps_per_s_image": env_steps_per_second(["obs=image"]),
        "env_steps_per_s_state": env_steps_per_second(["obs=state"]),
        "render_observation_ms": render_ms(),
    }
    out = Path("outputs/bench.json")
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    for k, v in results.items():
        log.info("%-26s %8.3f", k, v)
    log.info("-> %s", out)


if __name__ == "__main__":
    main()
