"""Learner benchmarks: updates/s and framework overhead, actor latency, async vs sync.

- Learner updates/s for DSAC-AE at Table I settings (140 px, batch 512) and at the CPU preset,
  at the default precision (``auto``), through the TorchRL replay buffer (memory-mapped
  storage) vs a bare loop that indexes plain tensors and runs the same ``update`` (the same
  network math). Their ratio is the cost of the framework's data path.
- The same updates in fp32 and bf16 (``algo.precision``) against the FLOP floor: the FLOPs of
  one update (counted by ``torch.utils.flop_counter``) divided by the rate of a 2048² matrix
  product of the same dtype and thread count, measured in the same run. ``floor_ratio`` =
  floor time ÷ update time: 1.0 would be an update as fast as the matrix units allow.
- Host memory (``train.host_memory``): the Table I update with the allocator's default
  (``release``: every large tensor a fresh ``mmap``) and with freed pages kept (``reuse``, the
  default), in both precisions, and the process's peak resident size after each mode.
  Measured first, ``release`` before ``reuse``: the setting is process-wide, and the peak
  only grows.
- Actor action selection on the CPU with one thread, as in the paper's actor process: the
  collector's TensorDict policy (sampling π), p50 and p99.
- Async vs sync: the same env steps and updates through ``Trainer`` in both modes. The update
  rate is set, from the collection and update rates measured in the same run, so collection
  and learning cost the same, as on the real robot, where one 0.5 s action and one GPU update
  are comparable; the speed-up is what running them side by side buys (at most 2).
"""

from __future__ import annotations

import copy
import functools
import logging
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import TensorDict
from torch.utils.flop_counter import FlopCounterMode
from torchrl.data import LazyMemmapStorage, TensorDictReplayBuffer

from ..algos import Batch, make_agent
from ..algos.pixels import PixelEncoder, bf16_runs_natively
from ..config.compose import compose
from ..env.make import make_env
from ..export import median_ms
from ..train.actor_runtime import onnxruntime_available, resolve_actor_runtime
from ..train.host_memory import set_host_memory
from ..train.policy import make_collector_policy
from ..train.trainer import Trainer, spaces

log = logging.getLogger(__name__)
CPU = torch.device("cpu")


@functools.cache
def _precisions() -> tuple[str, ...]:
    """The precisions worth timing here: bf16 only where it has kernels. On an AVX2-only
    CPU PyTorch emulates it (``emulated_bf16_matmul_gflops`` in ``run``), and one Table I
    update would take hours."""
    if bf16_runs_natively(CPU):
        return ("fp32", "bf16")
    log.warning("this CPU has no bf16 kernels (no AVX-512): bf16 is not timed")
    return ("fp32",)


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
    set_host_memory(cfg.train.host_memory)  # as Trainer does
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

        framework()  # warm-up
        bare()
        t_fw: list[float] = []
        t_bare: list[float] = []
        for _ in range(updates):  # interleaved, so machine noise hits both alike
            for fn, acc in ((framework, t_fw), (bare, t_bare)):
                t0 = time.perf_counter()
                fn()
                acc.append(time.perf_counter() - t0)
    fw, br = float(np.median(t_fw)), float(np.median(t_bare))
    return {"updates_per_s": 1 / fw, "bare_updates_per_s": 1 / br, "overhead_ratio": fw / br}


def matmul_gflops(dtype: torch.dtype, n: int = 2048, reps: int = 10) -> float:
    """The machine's matrix-product rate at this dtype and thread count (median of reps)."""
    a, b = torch.randn(n, n, dtype=dtype), torch.randn(n, n, dtype=dtype)
    a @ b
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        a @ b
        times.append(time.perf_counter() - t0)
    return 2 * n**3 / float(np.median(times)) / 1e9


def _unfuse(modules) -> None:
    """The fused conv + ReLU is a oneDNN call the FLOP counter does not see: count the same
    math through the plain layers."""
    for module in modules:
        for m in module.modules():
            if isinstance(m, PixelEncoder):
                m.fused = False


def update_flops(overrides: list[str]) -> float:
    """FLOPs of one ``agent.update`` at these settings (forward, backward, all networks)."""
    cfg = compose([*overrides, "algo.precision=fp32"])
    size, batch, channels = cfg.obs.image_size, cfg.algo.batch_size, 1 + cfg.obs.frames
    agent = make_agent(cfg.algo, (channels, size, size), 10, CPU)
    _unfuse(agent.modules.values())
    td = _random_transitions(batch, size, channels=channels)
    counter = FlopCounterMode(display=False)
    with counter:
        agent.update(Batch.from_tensordict(td, CPU))
    return float(counter.get_total_flops())


def precision_floor(overrides: list[str], updates: int) -> dict[str, float]:
    """Updates/s in fp32 and bf16, each against the matrix-product floor of its dtype."""
    flops = update_flops(overrides)
    out = {"gflop_per_update": flops / 1e9}
    dtypes = {"fp32": torch.float32, "bf16": torch.bfloat16}
    for precision in _precisions():
        rate = learner_updates([*overrides, f"algo.precision={precision}"], updates)
        out[f"{precision}_updates_per_s"] = rate["bare_updates_per_s"]
        out[f"{precision}_matmul_gflops"] = gflops = matmul_gflops(dtypes[precision])
        floor_s = flops / (gflops * 1e9)
        out[f"{precision}_floor_ratio"] = floor_s * rate["bare_updates_per_s"]
    if "bf16" not in _precisions():
        return out
    fp32_floor_s = flops / (out["fp32_matmul_gflops"] * 1e9)
    out["bf16_vs_fp32_floor_ratio"] = fp32_floor_s * out["bf16_updates_per_s"]
    out["bf16_speedup"] = out["bf16_updates_per_s"] / out["fp32_updates_per_s"]
    return out


def _peak_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB on Linux


def host_memory(updates: int) -> dict[str, float]:
    """Table I updates/s under each ``train.host_memory``, both precisions, and the peak
    resident size after each mode (the process's peak: release is measured first)."""
    out: dict[str, float] = {}
    for mode in ("release", "reuse"):
        for precision in _precisions():
            overrides = [f"algo.precision={precision}", f"train.host_memory={mode}"]
            rate = learner_updates(overrides, updates)
            out[f"{precision}_{mode}_updates_per_s"] = rate["bare_updates_per_s"]
        out[f"{mode}_peak_rss_gb"] = _peak_rss_gb()
    for precision in _precisions():
        out[f"{precision}_reuse_speedup"] = (
            out[f"{precision}_reuse_updates_per_s"] / out[f"{precision}_release_updates_per_s"]
        )
    return out


def _policy_p50_p99(policy, obs: torch.Tensor, calls: int) -> tuple[float, float]:
    times = []
    for i in range(calls + 50):
        td = TensorDict({"observation": obs}, batch_size=[])
        t0 = time.perf_counter()
        policy(td)
        if i >= 50:
            times.append(time.perf_counter() - t0)
    ms = np.asarray(times) * 1e3
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99))


def actor_latency(calls: int = 2000) -> dict[str, float]:
    """p50/p99 of the collector's policy on one 140 px image, one thread, in each
    ``train.actor_runtime`` (``p50_ms``: the default's), and p50 against the actor's FLOP
    floor (its counted FLOPs at the 1-thread fp32 matrix rate); p50s of the path-feature
    actor of ``experiment=fig1_state`` too. ONNX Runtime: the first action (export and
    ONNX Runtime session), an ONNX Runtime session rebuilt from new weights, and its ``run``
    alone."""
    torch.set_num_threads(1)
    cfg = compose([])
    size = cfg.obs.image_size
    agent = make_agent(cfg.algo, (2, size, size), 10, CPU)
    obs = _random_transitions(1, size)["observation"][0]
    out: dict[str, float] = {}
    runtimes = ("torch", "onnxruntime") if onnxruntime_available() else ("torch",)
    state_cfg = compose(["experiment=fig1_state"])
    env = make_env(state_cfg)
    state_shape, n_actions = spaces(env, state_cfg)
    env.close()
    state_agent = make_agent(state_cfg.algo, state_shape, n_actions, CPU)
    features = torch.randn(state_shape)
    for runtime in runtimes:
        policy = make_collector_policy(agent, obs_ndim=3, random_steps=0, runtime=runtime)
        if runtime == "onnxruntime":
            t0 = time.perf_counter()
            policy(TensorDict({"observation": obs}, batch_size=[]))
            out["onnxruntime_first_action_ms"] = (time.perf_counter() - t0) * 1e3
            fast, x = policy.module._fast, obs.unsqueeze(0)
            out["onnxruntime_rebuild_ms"] = median_ms(type(fast).refresh, fast, 10)
            out["onnxruntime_run_p50_ms"] = median_ms(fast, x, calls)
        out[f"{runtime}_p50_ms"], out[f"{runtime}_p99_ms"] = _policy_p50_p99(policy, obs, calls)
        policy = make_collector_policy(state_agent, obs_ndim=1, random_steps=0, runtime=runtime)
        out[f"state_{runtime}_p50_ms"], _ = _policy_p50_p99(policy, features, calls)
    default = resolve_actor_runtime(cfg.train.actor_runtime, images=True)
    out["p50_ms"], out["p99_ms"] = out[f"{default}_p50_ms"], out[f"{default}_p99_ms"]
    if "onnxruntime" in runtimes:
        out["onnxruntime_speedup"] = out["torch_p50_ms"] / out["onnxruntime_p50_ms"]
        out["state_onnxruntime_speedup"] = (
            out["state_torch_p50_ms"] / out["state_onnxruntime_p50_ms"]
        )
    actor = copy.deepcopy(agent.actor)
    _unfuse([actor])
    counter = FlopCounterMode(display=False)
    with torch.inference_mode(), counter:
        actor(obs.unsqueeze(0).float())
    floor_ms = counter.get_total_flops() / (matmul_gflops(torch.float32) * 1e9) * 1e3
    out["mflop"] = counter.get_total_flops() / 1e6
    out["floor_ms"] = floor_ms
    out["p50_over_floor"] = out["p50_ms"] / floor_ms
    if "onnxruntime" in runtimes:
        out["onnxruntime_run_over_floor"] = out["onnxruntime_run_p50_ms"] / floor_ms
    return out


def _train(overrides: list[str]) -> tuple[float, float, float]:
    """(wall s, steady env steps/s, updates) of one ``Trainer`` run."""
    with tempfile.TemporaryDirectory() as d:
        trainer = Trainer(compose(overrides), Path(d) / "run")
        t0 = time.perf_counter()
        p = trainer.run()
        end = time.perf_counter()
    first = trainer.first_batch_at if trainer.first_batch_at is not None else t0
    return end - t0, (p.env_steps - 50) / (end - first), float(p.updates)


def async_vs_sync(steps: int = 3000) -> dict[str, float]:
    """The same env steps and updates in both modes, at an update rate that makes learning
    cost what collecting costs (the paper's setting: one robot action and one GPU update are
    comparable), so side by side could at best halve the time. Calibrated in this run: the
    collector's env steps/s alone (sync, no updates), and the learner's updates/s on the
    one thread it has in async mode on 2 cores (``learner_threads_for``)."""
    base = [
        "experiment=quickstart",
        f"train.total_steps={steps}",
        "train.eval_every=0",
        "train.checkpoint_every=0",
        "train.log_every=1000",
        "train.progress=false",
        "train.sync_every=50",
        "algo.random_steps=0",
    ]
    torch.set_num_threads(2)
    # collection alone: the first update comes with the last batch (a run that would never
    # update is refused as one that cannot learn), one update in `steps` env steps
    collect_only = [*base, "train.mode=sync", f"algo.learning_starts={steps - 1}"]
    _, collect_rate, _ = _train(collect_only)
    # what the actor's runtime is worth to collection: the same steps with a torch actor
    _, collect_torch, _ = _train([*collect_only, "train.actor_runtime=torch"])
    torch.set_num_threads(1)
    update_rate = learner_updates(["experiment=quickstart"], 15)["bare_updates_per_s"]
    ratio = update_rate / collect_rate  # updates per env step that cost what the step costs
    out: dict[str, float] = {
        "collect_steps_per_s": collect_rate,
        "collect_steps_per_s_torch_actor": collect_torch,
        "learner_1thread_updates_per_s": update_rate,
        "updates_per_step": ratio,
    }
    for mode in ("sync", "async"):
        torch.set_num_threads(2)
        wall, steady, updates = _train(
            [
                *base,
                f"train.mode={mode}",
                "algo.learning_starts=64",
                f"algo.updates_per_step={ratio}",
            ]
        )
        out[f"{mode}_wall_s"], out[f"{mode}_steady_steps_per_s"] = wall, steady
        out[f"{mode}_updates"] = updates
    out["speedup_wall"] = out["sync_wall_s"] / out["async_wall_s"]
    out["speedup_steady"] = out["async_steady_steps_per_s"] / out["sync_steady_steps_per_s"]
    return out


def run() -> dict[str, float]:
    results: dict[str, float] = {}
    torch.set_num_threads(2)
    if "bf16" not in _precisions():
        # why bf16 is not timed here: a small product, since emulated it is that slow
        results["emulated_bf16_matmul_gflops"] = matmul_gflops(torch.bfloat16, n=512, reps=2)
    for k, v in host_memory(3).items():
        results[f"host_memory_table1_140px_b512_{k}"] = v
    for name, overrides, n in (
        ("table1_140px_b512", [], 3),
        ("quickstart_48px_b64", ["experiment=quickstart"], 15),
        ("budget_cpu_64px_b64", ["experiment=paper_fig5", "budget=cpu"], 15),
    ):
        for k, v in learner_updates(overrides, n).items():
            results[f"learner_{name}_{k}"] = v
    for name, overrides, n in (
        ("table1_140px_b512", [], 3),
        ("fig1_image_64px_b64", ["experiment=fig1_image"], 15),
    ):
        for k, v in precision_floor(overrides, n).items():
            results[f"precision_{name}_{k}"] = v
    for k, v in actor_latency().items():
        results[f"actor_latency_{k}"] = v
    for k, v in async_vs_sync().items():
        results[f"train_{k}"] = v
    return results
