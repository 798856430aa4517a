"""Learner benchmarks: updates/s and framework overhead, actor latency, async vs sync.

- Learner updates/s for DSAC-AE at Table I settings (140 px, batch 512) and at the CPU preset,
  through the TorchRL replay buffer (memory-mapped storage) vs a bare loop that indexes plain
  tensors and runs the same ``update`` (the same network math). Their ratio is the cost of the
  framework's data path.
- Actor action selection on the CPU with one thread, as in the paper's actor process: the
  collector's TensorDict policy (sampling π), p50 and p99.
- Async vs sync: the same env steps and updates through ``Trainer`` in both modes. The update
  rate is set so collection and learning cost about the same, as on the real robot, where one
  0.5 s action and one GPU update are comparable; the speed-up is what running them side by
  side buys.
"""

from __future__ import annotations

import logging
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import TensorDict
from torchrl.data import LazyMemmapStorage, TensorDictReplayBuffer

from ..algos import Batch, make_agent
from ..config.compose import compose
from ..train.policy import make_collector_policy
from ..train.trainer import Trainer

log = logging.getLogger(__name__)
CPU = torch.device("cpu")


def _random_transitions(n: int, size: int, seed: int = 0, channels: int = 2) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    obs = (torch.rand(n, channels, size, size, generator=g) > 0.95).to(torch.uint8)
    return TensorDict(
        {
            "observation": obs,
            "action": F.one_hot(torch.randint(10, (n,), generator=g), 10),
            ("next", "observation"): obs.roll(1, 0),
            ("next", "reward"): torch.randn(n, 1, generator=g),
            ("next", "terminated"): torch.rand(n, 1, generator=g) > 0.95,
            ("next", "done"): torch.zeros(n, 1, dtype=torch.bool),
        },
        batch_size=[n],
    )


def learner_updates(overrides: list[str], updates: int, buffer_n: int = 2048) -> dict[str, float]:
    cfg = compose(overrides)
    size, batch, channels = cfg.obs.image_size, cfg.algo.batch_size, 1 + cfg.obs.frames
    agent = make_agent(cfg.algo, (channels, size, size), 10, CPU)
    data = _random_transitions(buffer_n, size, channels=channels)
    with tempfile.TemporaryDirectory() as scratch:
        rb = TensorDictReplayBuffer(
            storage=LazyMemmapStorage(buffer_n, scratch_dir=scratch), batch_size=batch
        )
        rb.extend(data)
        plain = {k: data.get(k).contiguous() for k in data.keys(True, True)}

        def framework() -> None:
            agent.update(Batch.from_tensordict(rb.sample(batch), CPU))

        def bare() -> None:
            i = torch.randint(buffer_n, (batch,))
            agent.update(
                Batch(
                    obs=plain["observation"][i],
                    action=plain["action"][i],
                    reward=plain[("next", "reward")][i].reshape(-1),
                    next_obs=plain[("next", "observation")][i],
                    not_terminal=1.0 - plain[("next", "terminated")][i].reshape(-1).float(),
                )
            )

        framework(), bare()  # warm-up
        t_fw, t_bare = [], []
        for _ in range(updates):  # interleaved, so machine noise hits both alike
            for fn, acc in ((framework, t_fw), (bare, t_bare)):
                t0 = time.perf_counter()
                fn()
                acc.append(time.perf_counter() - t0)
    fw, br = float(np.median(t_fw)), float(np.median(t_bare))
    return {"updates_per_s": 1 / fw, "bare_updates_per_s": 1 / br, "overhead_ratio": fw / br}


def actor_latency(calls: int = 2000) -> dict[str, float]:
    torch.set_num_threads(1)
    cfg = compose([])
    size = cfg.obs.image_size
    agent = make_agent(cfg.algo, (2, size, size), 10, CPU)
    policy = make_collector_policy(agent, obs_ndim=3, random_steps=0)
    obs = _random_transitions(1, size)["observation"][0]
    times = []
    for i in range(calls + 50):
        td = TensorDict({"observation": obs}, batch_size=[])
        t0 = time.perf_counter()
        policy(td)
        if i >= 50:
            times.append(time.perf_counter() - t0)
    ms = np.asarray(times) * 1e3
    return {"p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99))}


def async_vs_sync(steps: int = 3000) -> dict[str, float]:
    base = [
        "experiment=quickstart",
        f"train.total_steps={steps}",
        "train.eval_every=0",
        "train.checkpoint_every=0",
        "train.log_every=1000",
        "train.progress=false",
        "train.sync_every=50",
        "algo.random_steps=0",
        "algo.learning_starts=64",
        "algo.updates_per_step=0.0625",
    ]
    out: dict[str, float] = {}
    for mode in ("sync", "async"):
        torch.set_num_threads(2)
        with tempfile.TemporaryDirectory() as d:
            trainer = Trainer(compose([*base, f"train.mode={mode}"]), Path(d) / "run")
            t0 = time.perf_counter()
            p = trainer.run()
            end = time.perf_counter()
        out[f"{mode}_wall_s"] = end - t0
        out[f"{mode}_steady_steps_per_s"] = (p.env_steps - 50) / (end - trainer.first_batch_at)
        out[f"{mode}_updates"] = float(p.updates)
    out["speedup_wall"] = out["sync_wall_s"] / out["async_wall_s"]
    out["speedup_steady"] = out["async_steady_steps_per_s"] / out["sync_steady_steps_per_s"]
    return out


def run() -> dict[str, float]:
    results: dict[str, float] = {}
    torch.set_num_threads(2)
    for name, overrides, n in (
        ("table1_140px_b512", [], 3),
        ("quickstart_48px_b64", ["experiment=quickstart"], 15),
        ("budget_cpu_64px_b64", ["experiment=paper_fig5", "budget=cpu"], 15),
    ):
        for k, v in learner_updates(overrides, n).items():
            results[f"learner_{name}_{k}"] = v
    for k, v in actor_latency().items():
        results[f"actor_latency_{k}"] = v
    for k, v in async_vs_sync().items():
        results[f"train_{k}"] = v
    return results
