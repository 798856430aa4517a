"""The actors: TorchRL collectors in this process (``sync``), in processes of their own
(``async``, paper Sec. 2.3) or as Ray actors (``ray``), and the learner's share of the cores
beside them."""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
from dataclasses import replace
from datetime import timedelta
from typing import Any

from torchrl.collectors import Collector

from ..config.schema import Config, TrainConfig
from .errors import TrainingError
from .workers import EnvFactory

log = logging.getLogger(__name__)

RAY_JOIN_TIMEOUT = timedelta(minutes=10)


def learner_threads_for(train: TrainConfig, cores: int) -> int:
    """The learner's share of ``cores``: a core is left to each local actor process
    (async mode) instead of fighting it for one."""
    actors = 0 if train.mode == "sync" else train.num_collectors
    return max(1, cores - actors)


def for_one_robot(cfg: Config) -> Config:
    """A real robot has one connection and one wire: collect in this process, and leave
    evaluation to `vasctk eval` (it would move the wire under the collector's episode).
    Returns the config to train with; the caller's is left as it was."""
    t = cfg.train
    if t.mode != "sync" or t.num_collectors != 1:
        log.info("backend=%s: one robot, so train.mode=sync with one collector", cfg.backend.name)
        t = replace(t, mode="sync", num_collectors=1)
    if t.eval_every:
        log.info(
            "backend=%s: periodic evaluation is off (it would interrupt the collector's "
            "episode on the one robot); evaluate with `vasctk eval run=<run dir> backend=%s`",
            cfg.backend.name,
            cfg.backend.name,
        )
        t = replace(t, eval_every=0)
    return replace(cfg, train=t)


def _standard_start_method() -> None:
    """Inside a joblib worker (hydra/launcher=joblib) the global start method is loky's,
    whose process launcher TorchRL's actor processes cannot use (they failed with
    "'_ProcessNoWarn' object has no attribute 'env'"). Such a worker is a process of its own,
    so its global setting can go back to spawn, TorchRL's default."""
    if mp.get_start_method(allow_none=True) not in (None, "fork", "spawn", "forkserver"):
        mp.set_start_method("spawn", force=True)


def make_collector(cfg: Config, policy: Any, frames: int, env: Any = None) -> Collector:
    """The collector ``train.mode`` names, running ``policy`` for ``frames`` env steps in
    batches of ``train.sync_every``; ``env``: the env already built in this process, which a
    sync collector steps (a real robot is driven through one connection)."""
    t = cfg.train
    kwargs: dict[str, Any] = dict(
        frames_per_batch=t.sync_every,
        total_frames=frames,
        device="cpu",
        storing_device="cpu",
        auto_register_policy_transforms=False,
    )
    if t.mode == "sync":
        return Collector(EnvFactory(cfg, cfg.seed, env=env), policy, **kwargs)
    factory = EnvFactory(cfg, cfg.seed, main_pid=os.getpid())
    _standard_start_method()
    if t.mode == "async":
        return Collector(
            factory,
            policy,
            backend="process",
            num_collectors=t.num_collectors,
            sync=False,
            **kwargs,
        )
    try:
        import ray  # noqa: F401
    except ImportError as e:
        raise TrainingError("train.mode=ray needs Ray: pip install 'vasctk[ray]'") from e
    init = {"address": t.ray_address} if t.ray_address else local_ray_instance(t)
    kwargs.pop("auto_register_policy_transforms")  # not a RayCollector argument
    from torchrl.weight_update import _ray as ray_weights

    # TorchRL's weight sync waits 60 s (a module constant) for each Ray actor to join it; an
    # actor's start (torch, the simulator, the env) took longer on a loaded 2-core machine
    ray_weights._DIST_TIMEOUT = RAY_JOIN_TIMEOUT
    return Collector(
        factory,
        policy,
        backend="ray",
        num_collectors=t.num_collectors,
        sync=False,
        backend_options={"ray_init_config": init, "collector_class": RayWorkerCollector},
        **kwargs,
    )


def local_ray_instance(t: TrainConfig) -> dict:
    """``ray.init`` settings of the local instance ``train.mode=ray`` starts when no
    ``train.ray_address`` is given. Ray 2.60's gRPC servers (GCS, raylet, workers) listen on
    every interface whatever the node address, and no setting moves them to loopback; what
    keeps others out of the instance is Ray's token authentication, on by default, so a
    local instance is refused with it turned off. The node's address is loopback (nothing
    is advertised on the network) and the dashboard is off."""
    if os.environ.get("RAY_AUTH_MODE", "").strip().lower() == "disabled":
        raise TrainingError(
            "train.mode=ray with RAY_AUTH_MODE=disabled: the local Ray instance's servers "
            "listen on every network interface, and without Ray's token authentication "
            "anyone who reaches this machine could run code in it. Unset RAY_AUTH_MODE, or "
            "join a cluster you secured yourself with train.ray_address=<address> "
            "(https://docs.ray.io/en/latest/ray-security/index.html)"
        )
    return {
        "num_cpus": max(2, t.num_collectors),
        "_node_ip_address": "127.0.0.1",
        "include_dashboard": False,
    }


class RayWorkerCollector(Collector):
    """TorchRL's collector as a Ray actor, with a one-line repr: Ray names an actor's log
    lines by its repr, and the collector's own repr is 76 lines (the env, transforms and
    policy), printed into the training log at start."""

    def __repr__(self) -> str:
        return "Collector"
