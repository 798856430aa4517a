"""The training runtime: TorchRL collectors feed a replay buffer, the learner updates.

Modes (``train.mode``):

- ``async`` (default, paper Sec. 2.3): the actor runs in its own process(es) with a CPU copy
  of encoder + policy and keeps collecting while the learner updates; every
  ``train.sync_every`` env steps the learner's weights are copied to it.
- ``sync``: collect ``sync_every`` steps, then update, in one process. For debugging.
- ``ray``: the actors are TorchRL Ray collectors, so they can run on other hosts of a Ray
  cluster (``train.ray_address``); needs ``pip install vasctk[ray]``.
"""

from __future__ import annotations

import logging
import math
import multiprocessing as mp
import os
import random
import shutil
import signal
import socket
import threading
import time
from collections import deque
from dataclasses import replace
from datetime import timedelta
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import TensorDict, TensorDictBase
from torchrl.collectors import Collector
from torchrl.data import LazyMemmapStorage, LazyTensorStorage, TensorDictReplayBuffer
from tqdm import tqdm

from ..algos import Agent, Batch, make_agent, resolve_device
from ..algos.returns import n_step_targets
from ..config.schema import Config
from ..config.validate import training_problems, validate
from ..env.make import make_env
from ..evaluation import run_episodes, summarize
from ..evaluation.policies import agent_policy, scripted
from ..recordings.format import read_index
from ..recordings.recorder import record
from ..recordings.replay import RecordedTransitions
from ..runs import checkpoint as ckpt
from .actor_runtime import resolve_actor_runtime
from .host_memory import set_host_memory
from .loggers import make_trackers
from .metrics import MetricsWriter, run_tags
from .policy import make_collector_policy
from .workers import EnvFactory

log = logging.getLogger(__name__)

RAY_JOIN_TIMEOUT = timedelta(minutes=10)
BUFFER_KEYS = [
    "observation",
    "action",
    ("next", "observation"),
    ("next", "reward"),
    ("next", "terminated"),
    ("next", "done"),
]
N_STEP_KEYS = [*BUFFER_KEYS, ("next", "discount")]


class TrainingError(RuntimeError):
    pass


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def make_buffer(cfg, run_dir: Path) -> TensorDictReplayBuffer:
    size = cfg.algo.buffer_size
    if cfg.train.buffer_storage == "memmap":
        # a working copy only: the checkpoint keeps the buffer in checkpoints/replay
        scratch = run_dir / "buffer"
        shutil.rmtree(scratch, ignore_errors=True)
        storage = LazyMemmapStorage(size, scratch_dir=str(scratch), device="cpu")
    elif cfg.train.buffer_storage == "memory":
        storage = LazyTensorStorage(size, device="cpu")
    else:
        raise TrainingError(
            f"train.buffer_storage='{cfg.train.buffer_storage}' is unknown: use memmap or memory"
        )
    # no batch size here: each sample names its own (a batch may be split with demonstrations)
    return TensorDictReplayBuffer(storage=storage)


def _spaces(env, cfg) -> tuple[tuple[int, ...], int]:
    return env.observation_shape, (env.actions.n if cfg.action.kind == "discrete" else 2)


def learner_threads_for(train, cores: int) -> int:
    """The learner's share of ``cores``: a core is left to each local actor process
    (async mode) instead of fighting it for one."""
    actors = 0 if train.mode == "sync" else train.num_collectors
    return max(1, cores - actors)


def _standard_start_method() -> None:
    """Inside a joblib worker (hydra/launcher=joblib) the global start method is loky's,
    whose process launcher TorchRL's actor processes cannot use (they failed with
    "'_ProcessNoWarn' object has no attribute 'env'"). Such a worker is a process of its own,
    so its global setting can go back to spawn, TorchRL's default."""
    if mp.get_start_method(allow_none=True) not in (None, "fork", "spawn", "forkserver"):
        mp.set_start_method("spawn", force=True)


def _make_collector(cfg, policy, frames: int, env=None):
    t = cfg.train
    kwargs = dict(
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
    init = {"address": t.ray_address} if t.ray_address else _local_ray_instance(t)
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


def _local_ray_instance(t) -> dict:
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


def _one_robot(cfg):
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


class Terminated(KeyboardInterrupt):
    """SIGTERM, what SLURM sends on pre-emption or at the time limit: handled as Ctrl-C is
    (last.pt saved, a clean exit), with status 143 (128 + 15)."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated


OWNER = ".owner"  # pid and host of the process that trains in a run directory


def _claim(run_dir: Path, resume: bool) -> None:
    """Make this process the run directory's only trainer. Creating the owner file is
    atomic (O_EXCL), so of two runs started in the same directory (the same second of a
    timestamped default) one gets it and the other is refused before it writes anything.
    A resume takes over the file of a trainer that is no longer alive."""
    path = run_dir / OWNER
    me = f"{os.getpid()} {socket.gethostname()}\n"
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        pid, _, host = path.read_text().strip().partition(" ")
        if pid == str(os.getpid()) and host == socket.gethostname():
            return  # this process claimed it already (a notebook building a second Trainer)
        alive = host == socket.gethostname() and pid.isdigit() and _alive(int(pid))
        if not resume or alive:
            raise TrainingError(
                f"run directory {run_dir} already holds a run "
                f"({'being trained by' if alive else 'started by'} pid {pid} on {host}): "
                f"continue it with `vasctk train resume={run_dir}` or pick another "
                "hydra.run.dir"
            ) from None
        path.write_text(me)
        return
    with os.fdopen(fd, "w") as f:
        f.write(me)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Trainer:
    """One training run in ``run_dir``: new (``resume=False``) or continued."""

    def __init__(self, cfg, run_dir: Path, resume: bool = False) -> None:
        validate(cfg)  # ranges and choices (a config built by hand was never composed)
        problems = training_problems(cfg, resume=resume)
        if problems:
            raise TrainingError("; ".join(problems))
        try:
            resolve_actor_runtime(cfg.train.actor_runtime)
        except ValueError as e:
            raise TrainingError(str(e)) from None
        set_host_memory(cfg.train.host_memory)  # before the first large tensor
        if cfg.backend.one_robot():
            cfg = _one_robot(cfg)
        self.cfg, self.run_dir = cfg, Path(run_dir)
        self.ckpt_dir = self.run_dir / "checkpoints"
        if not resume and (self.ckpt_dir / "last.pt").exists():
            raise TrainingError(
                f"run directory {self.run_dir} already holds a run: continue it with "
                f"`vasctk train resume={self.run_dir}` or pick another hydra.run.dir"
            )
        self.run_dir.mkdir(parents=True, exist_ok=True)
        _claim(self.run_dir, resume)
        seed_everything(cfg.seed)
        self.device = resolve_device(cfg.device)
        # one env in this process: the spaces are read off it, and it evaluates if asked to
        env = make_env(cfg)
        self.obs_shape, self.action_size = _spaces(env, cfg)
        # across an anatomy set: its (anatomy, target) pairs, for the demonstrations
        self._set_pairs = [(env.envs[i].phantom.name, t) for i, t in getattr(env, "pairs", [])]
        self._robot_env = env if cfg.backend.one_robot() else None
        if cfg.train.eval_every > 0 or self._robot_env is not None:
            self.eval_env = env
        else:
            self.eval_env = None
            env.close()
        self.agent: Agent = make_agent(cfg.algo, self.obs_shape, self.action_size, self.device)
        precision = getattr(self.agent.encoder, "precision", None)  # pixel networks only
        if precision is not None:
            log.info(
                "learner on %s, pixel networks in %s%s", self.device, precision,
                " (algo.precision=auto)" if cfg.algo.precision == "auto" else "",
            )  # fmt: skip
        self.meta = {
            "algo": cfg.algo.name,
            "obs_shape": list(self.obs_shape),
            "action_size": self.action_size,
        }
        self.buffer = make_buffer(cfg, self.run_dir)
        self.progress = ckpt.Progress()
        if resume:
            self._resume()
        resume_at = self.progress.env_steps if resume else None
        self.metrics = MetricsWriter(
            self.run_dir / "metrics.parquet",
            run_tags(cfg),
            trackers=make_trackers(cfg, self.run_dir, resume_at),
            resume_at=resume_at,
        )
        # demonstrations in their own buffer (algo.demo_fraction > 0) are never flushed by new
        # experience; they are not in checkpoints, so a resumed run reads them again
        self.demo_buffer: TensorDictReplayBuffer | None = None
        if cfg.train.prefill and (not resume or cfg.algo.demo_fraction > 0):
            self.prefill(self._demonstrations(cfg.train.prefill), fresh=not resume)
        self._returns: deque[float] = deque(maxlen=10)  # the paper's "last 10 trajectories"
        self._successes: deque[float] = deque(maxlen=10)
        self._loss_sums: dict[str, torch.Tensor] = {}  # summed on the learner's device
        self._loss_count = 0
        self._update_credit = 0.0
        self.first_batch_at: float | None = None  # steady-state timing (benchmarks)

    # ------------------------------------------------------------------ checkpoints

    def _resume(self) -> None:
        last = self.ckpt_dir / "last.pt"
        blob = ckpt.read(last)
        ckpt.check_compatible(blob, self.meta, last)
        if not blob["agent"]["optimizers"]:
            raise TrainingError(
                f"{last} holds a policy without its optimisers' state (an exported run): it "
                "evaluates, it does not resume; train anew from its config"
            )
        self.progress = ckpt.restore(blob, self.agent)
        replay = self.ckpt_dir / "replay"
        if replay.is_dir() and not self.cfg.train.resume_buffer:
            log.warning("train.resume_buffer=false: resuming with an empty replay buffer")
        elif replay.is_dir():
            self._load_buffer(replay, blob["meta"].get("replay_digests"), last)
        elif blob["meta"].get("replay_digests") or blob["meta"].get("replay_dropped"):
            log.warning(
                "%s has no replay buffer (dropped at the run's end, train.keep_buffer=false, "
                "or deleted): resuming with an empty one",
                self.ckpt_dir,
            )
        log.info(
            "resuming %s at %d env steps, %d updates (%d transitions in the buffer)",
            self.run_dir,
            self.progress.env_steps,
            self.progress.updates,
            len(self.buffer),
        )

    def _load_buffer(self, replay: Path, digests: dict | None, last: Path) -> None:
        """The saved replay buffer, after its files match the digests ``last.pt`` holds."""
        way_out = (
            f"resume without it: vasctk train resume={self.run_dir} train.resume_buffer=false "
            "(the run goes on with an empty buffer)"
        )
        if (replay / "prefetch.pkl").exists():
            raise TrainingError(
                f"{replay}/prefetch.pkl is a pickle, which would run code when read, and vasctk "
                f"does not write one (a buffer saved by an older vasctk, or by someone else); "
                f"{way_out}"
            )
        if digests is not None:
            found = ckpt.folder_digests(replay)
            bad = sorted(k for k in set(digests) | set(found) if digests.get(k) != found.get(k))
            if bad:
                raise TrainingError(
                    f"the replay buffer in {replay} does not match the digests in {last} "
                    f"({', '.join(bad[:3])}{' ...' if len(bad) > 3 else ''} damaged, missing or "
                    f"unexpected); {way_out}"
                )
        try:
            self.buffer.loads(str(replay))
        except Exception as e:  # TorchRL raises JSON, OS and runtime errors for a bad folder
            raise TrainingError(
                f"the replay buffer in {replay} cannot be read ({type(e).__name__}: "
                f"{str(e).splitlines()[0] if str(e) else ''}); {way_out}"
            ) from None

    def save(self, periodic: bool = False, buffer: bool = True) -> Path:
        """``last.pt`` (and with ``periodic`` a step checkpoint); with ``buffer`` the replay
        buffer beside it, whose digests ``last.pt`` keeps; without, any saved buffer is
        deleted and ``last.pt`` says it was dropped."""
        self.progress.wall_time = self.metrics.wall_time()
        meta = self.meta
        if not buffer:
            shutil.rmtree(self.ckpt_dir / "replay", ignore_errors=True)
            meta = {**self.meta, "replay_dropped": True}
        elif len(self.buffer):
            # written beside the old one, then swapped in: a crash leaves a whole buffer
            # (and last.pt's digests say which one)
            tmp, replay = self.ckpt_dir / "replay.tmp", self.ckpt_dir / "replay"
            self.ckpt_dir.mkdir(parents=True, exist_ok=True)
            shutil.rmtree(tmp, ignore_errors=True)
            self.buffer.dumps(str(tmp))
            # TorchRL pickles its (unused, empty) prefetch queue: a file a resume would
            # unpickle, so it is not kept (loads() does without it)
            (tmp / "prefetch.pkl").unlink(missing_ok=True)
            meta = {**self.meta, "replay_digests": ckpt.folder_digests(tmp)}
            old = self.ckpt_dir / "replay.old"
            if replay.exists():
                replay.rename(old)
            tmp.rename(replay)
            shutil.rmtree(old, ignore_errors=True)
        last = ckpt.save(self.ckpt_dir / "last.pt", self.agent, self.progress, meta)
        if periodic:
            ckpt.save(
                self.ckpt_dir / f"step_{self.progress.env_steps:08d}.pt",
                self.agent,
                self.progress,
                self.meta,
            )
        return last

    # ------------------------------------------------------------------ offline data

    def _demonstrations(self, spec: str) -> list[tuple[Config, str]]:
        """``train.prefill=expert:N``: N episodes of the scripted expert, recorded once into the
        run's ``demonstrations/`` (a resumed run reads the same ones), on seeds 500 000 +
        ``seed`` · 1 000 onwards, apart from the evaluation seeds; any other value is the
        path of a recording. Across an anatomy set the N episodes go to (anatomy, target)
        pairs of the set drawn at random (seeded), each pair's in a folder of its own
        (a recording is of one phantom and target). Returns (config, folder) pairs."""
        if not spec.startswith("expert:"):
            return [(self.cfg, spec)]
        try:
            episodes = int(spec.split(":", 1)[1])
        except ValueError:
            episodes = 0
        if episodes < 1:
            raise TrainingError(
                f"train.prefill='{spec}': give the number of expert episodes, e.g. "
                "train.prefill=expert:20"
            )
        out = self.run_dir / "demonstrations"
        if not self._set_pairs:
            self._record_expert(self.cfg, out, episodes, 500_000 + 1_000 * self.cfg.seed)
            return [(self.cfg, str(out))]
        drawn = np.random.default_rng(500_000 + self.cfg.seed).integers(
            len(self._set_pairs), size=episodes
        )
        sources = []
        for k in sorted(set(drawn.tolist())):
            name, target = self._set_pairs[k]
            cfg = replace(self.cfg, phantom=replace(self.cfg.phantom, name=name, target=target))
            folder = out / f"{name}-target{target}"
            seeds = 600_000 + 100_000 * self.cfg.seed + 100 * k
            self._record_expert(cfg, folder, int((drawn == k).sum()), seeds)
            sources.append((cfg, str(folder)))
        return sources

    def _record_expert(self, cfg: Config, out: Path, episodes: int, seed: int) -> None:
        have = len(read_index(out)) if (out / "index.jsonl").exists() else 0
        if have < episodes:  # a run stopped while recording goes on where it stopped
            log.info("prefill: recording %d expert episodes into %s", episodes - have, out)
            expert = scripted("expert", cfg.action.kind == "discrete")
            record(
                replace(cfg, seed=seed + have), out, expert, episodes - have, not self._set_pairs
            )

    def prefill(self, sources: list[tuple[Config, str]], fresh: bool = True) -> int:
        """Recorded transitions (re-rendered under this run's obs and reward) into the replay
        buffer, or with ``algo.demo_fraction`` > 0 into a demonstration buffer of their own;
        then ``algo.pretrain_ae_steps`` auto-encoder updates on them. A resumed run
        (``fresh=False``) reads them again only into the demonstration buffer: the
        normaliser and the pre-trained auto-encoder, restored from the checkpoint, have
        seen them already."""
        readers = [RecordedTransitions(cfg, path) for cfg, path in sources]
        demos: list[TensorDictBase] = []
        n = episodes = 0
        discrete = self.cfg.action.kind == "discrete"
        for ep in (ep for transitions in readers for ep in transitions):
            action = torch.as_tensor(ep["action"])
            if discrete:
                action = F.one_hot(action.long(), self.action_size)
            steps = len(ep["reward"])
            td = TensorDict(
                {
                    "observation": torch.as_tensor(ep["obs"]),
                    "action": action,
                    ("next", "observation"): torch.as_tensor(ep["next_obs"]),
                    ("next", "reward"): torch.as_tensor(ep["reward"], dtype=torch.float32)[:, None],
                    ("next", "terminated"): torch.as_tensor(ep["terminated"])[:, None],
                    ("next", "done"): torch.as_tensor(ep["done"])[:, None],
                },
                batch_size=[steps],
            )
            if self.cfg.algo.demo_fraction > 0:
                demos.append(self._transitions(td, observe=fresh))
            else:
                self._store(td)
            n, episodes = n + steps, episodes + 1
        if demos:
            self.demo_buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(n, device="cpu"))
            self.demo_buffer.extend(torch.cat(demos))
        skipped = sum(t.skipped for t in readers)
        where = sources[0][1] if len(sources) == 1 else f"{len(sources)} recordings"
        log.info(
            "prefill: %d transitions from %d episodes of %s (%d damaged episodes skipped)",
            n, episodes, where, skipped,
        )  # fmt: skip
        self.metrics.log(0, "prefill", {"transitions": n, "episodes": episodes,
                                        "skipped_episodes": skipped})  # fmt: skip
        steps = self.cfg.algo.ae_pretraining_steps() if fresh else 0
        source = self.demo_buffer if self.demo_buffer is not None else self.buffer
        if steps and n:
            for i in range(steps):
                batch = source.sample(self.cfg.algo.batch_size)
                obs = batch["observation"].to(self.device)
                loss = self.agent.pretrain_autoencoder(obs)
                if i % 50 == 0 or i == steps - 1:
                    self.metrics.log(i, "pretrain", {"reconstruction": loss})
            log.info("pre-trained the auto-encoder for %d steps (loss %.4f)", steps, loss)
        return n

    # ------------------------------------------------------------------ evaluation

    def evaluate(self) -> dict[str, float]:
        """Deterministic episodes on fixed seeds (argmax / mean action), phase ``eval``."""
        policy = agent_policy(self.agent, discrete=self.cfg.action.kind == "discrete")
        seeds = [self.cfg.eval.seed + i for i in range(self.cfg.train.eval_episodes)]
        episodes = run_episodes(self.eval_env, policy, seeds)
        summary = summarize(episodes)
        self.metrics.log(self.progress.env_steps, "eval", summary)
        score = (summary["success_rate"], summary["total_reward"])
        if score > tuple(self.progress.best_score):
            self.progress.best_score = score
            ckpt.save(self.ckpt_dir / "best.pt", self.agent, self.progress, self.meta)
        return summary

    # ------------------------------------------------------------------ the loop

    def _record_episodes(self, batch: TensorDictBase) -> None:
        done = batch["next", "done"].reshape(-1)
        if not done.any():
            return
        returns = batch["next", "episode_reward"].reshape(-1)[done]
        success = batch["next", "success"].reshape(-1)[done]
        lengths = batch["next", "step_count"].reshape(-1)[done]
        for r, s, n in zip(returns.tolist(), success.tolist(), lengths.tolist(), strict=True):
            self.progress.episodes += 1
            self._returns.append(r)
            self._successes.append(float(s))
            self.metrics.log(
                self.progress.env_steps,
                "episode",
                {"episode_reward": r, "success": float(s), "episode_steps": n},
            )

    def _transitions(self, transitions: TensorDictBase, observe: bool = True) -> TensorDictBase:
        """Time-ordered transitions of one worker as the buffer keeps them: k-step
        transitions with ``algo.n_step`` > 1. Their observations update the normaliser."""
        a = self.cfg.algo
        if observe:
            self.agent.observe(transitions["observation"])
        if a.n_step > 1:
            td = transitions.select(*BUFFER_KEYS).clone()
            return n_step_targets(td, a.n_step, a.gamma).select(*N_STEP_KEYS)
        return transitions.select(*BUFFER_KEYS)

    def _store(self, transitions: TensorDictBase) -> None:
        self.buffer.extend(self._transitions(transitions))

    def _pinned(self, td: TensorDictBase) -> TensorDictBase:
        """For a GPU learner the sample in page-locked memory: only from there is the
        ``non_blocking`` copy in ``Batch.from_tensordict`` queued on the GPU's stream; from
        pageable memory the host waits for it."""
        return td.pin_memory() if self.device.type == "cuda" else td

    def _sample(self) -> Batch:
        """A minibatch; with a demonstration buffer, ``algo.demo_fraction`` of it comes from
        the demonstrations (marked, for the behaviour-cloning term)."""
        a = self.cfg.algo
        if self.demo_buffer is None:
            return Batch.from_tensordict(
                self._pinned(self.buffer.sample(a.batch_size)), self.device
            )
        n_demo = max(1, round(a.batch_size * a.demo_fraction))
        own = self.buffer.sample(a.batch_size - n_demo) if n_demo < a.batch_size else None
        demo = self.demo_buffer.sample(n_demo)
        td = torch.cat([own, demo]) if own is not None else demo
        batch = Batch.from_tensordict(self._pinned(td), self.device)
        batch.demo = torch.arange(td.shape[0], device=self.device) >= td.shape[0] - n_demo
        return batch

    def _learn(self, n_new: int) -> None:
        a = self.cfg.algo
        if len(self.buffer) < max(a.learning_starts, a.batch_size):
            return
        self._update_credit += n_new * a.updates_per_step
        n_updates = int(self._update_credit)
        self._update_credit -= n_updates
        for _ in range(n_updates):
            out = self.agent.update(self._sample())
            for k, v in out.items():
                self._loss_sums[k] = self._loss_sums[k] + v if k in self._loss_sums else v
            self._loss_count += 1
            self.progress.updates += 1

    def _log_train(self, steps_per_s: float, updates_per_s: float) -> None:
        values = {"steps_per_s": steps_per_s, "updates_per_s": updates_per_s}
        if self._loss_count:
            values.update({k: float(v) / self._loss_count for k, v in self._loss_sums.items()})
        if self._returns:
            values["mean_reward_last10"] = float(np.mean(self._returns))
            values["success_rate_last10"] = float(np.mean(self._successes))
        self.metrics.log(self.progress.env_steps, "train", values)
        self.metrics.flush()
        self._loss_sums, self._loss_count = {}, 0

    def _start_actor(self):
        """The collector and the CPU policy copy it runs (random for the first steps)."""
        cfg, t, p = self.cfg, self.cfg.train, self.progress
        frames = math.ceil((t.total_steps - p.env_steps) / t.sync_every) * t.sync_every
        random_left = max(0, cfg.algo.random_steps - p.env_steps)
        workers = 1 if t.mode == "sync" else t.num_collectors
        policy = make_collector_policy(
            self.agent,
            len(self.obs_shape),
            math.ceil(random_left / workers),
            cfg.algo.random_forward_bias(),
            t.actor_runtime,
        )
        log.info(
            "actor on cpu in %s (train.actor_runtime=%s)", policy.module.runtime, t.actor_runtime
        )
        collector = _make_collector(cfg, policy, frames, self._robot_env)
        collector.set_seed(cfg.seed + p.env_steps)
        if t.learner_threads > 0:
            torch.set_num_threads(t.learner_threads)
        elif t.mode != "sync" and self.device.type == "cpu":
            torch.set_num_threads(learner_threads_for(t, os.cpu_count() or 1))
        return collector, policy

    def _log_rates(self) -> tuple[float, float]:
        """A train row: env steps/s and updates/s since the last row, mean losses."""
        p, now = self.progress, time.perf_counter()
        dt = max(now - self._last["t"], 1e-9)
        sps = (p.env_steps - self._last["steps"]) / dt
        ups = (p.updates - self._last["updates"]) / dt
        self._log_train(sps, ups)
        self._last = {"t": now, "steps": p.env_steps, "updates": p.updates}
        return sps, ups

    def _periodic(self, bar: tqdm) -> None:
        """Logging, evaluation and checkpoints, each when its interval has passed."""
        t, p = self.cfg.train, self.progress
        if p.env_steps >= self._next["log"]:
            sps, ups = self._log_rates()
            self._next["log"] += t.log_every
            bar.set_postfix(
                steps_s=f"{sps:.0f}",
                upd_s=f"{ups:.0f}",
                R10=f"{np.mean(self._returns):.0f}" if self._returns else "-",
                succ10=f"{np.mean(self._successes):.0%}" if self._successes else "-",
            )
        if p.env_steps >= self._next["eval"]:
            s = self.evaluate()
            log.info(
                "eval at %d steps: success %.0f%%, reward %.1f, progress %.2f",
                p.env_steps, 100 * s["success_rate"], s["total_reward"], s["progress"],
            )  # fmt: skip
            self._next["eval"] += t.eval_every
        if p.env_steps >= self._next["checkpoint"]:
            self.save(periodic=True)
            self.metrics.flush()
            self._next["checkpoint"] += t.checkpoint_every

    def run(self) -> ckpt.Progress:
        t, p = self.cfg.train, self.progress
        if p.env_steps >= t.total_steps:
            log.info(
                "run already has %d of %d env steps; nothing to do", p.env_steps, t.total_steps
            )
            return p
        in_main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main else None
        try:
            return self._run(in_main)
        finally:
            if in_main:
                signal.signal(signal.SIGTERM, previous)

    def _run(self, handles_sigterm: bool) -> ckpt.Progress:
        t, p = self.cfg.train, self.progress
        collector, policy = self._start_actor()
        every = {"log": t.log_every, "eval": t.eval_every, "checkpoint": t.checkpoint_every}
        self._next = {k: p.env_steps + v if v > 0 else math.inf for k, v in every.items()}
        self._last = {"t": time.perf_counter(), "steps": p.env_steps, "updates": p.updates}
        bar = tqdm(
            total=t.total_steps,
            initial=p.env_steps,
            desc=f"train {self.cfg.algo.name}",
            unit="step",
            disable=not t.progress,
            dynamic_ncols=True,
        )
        interrupted = 0  # the exit status after a signal
        try:
            for batch in collector:
                if self.first_batch_at is None:
                    self.first_batch_at = time.perf_counter()
                n = batch.numel()
                p.env_steps += n
                self._store(batch.reshape(-1))
                self._record_episodes(batch)
                self._learn(n)
                # the actor copies the learner's weights every sync_every steps (one batch)
                policy.module.actor.load_state_dict(self.agent.actor.state_dict())
                collector.update_policy_weights_(TensorDict.from_module(policy))
                bar.update(n)
                self._periodic(bar)
                if p.env_steps >= t.total_steps:
                    break
        except KeyboardInterrupt as e:
            interrupted = 143 if isinstance(e, Terminated) else 130
        finally:
            if handles_sigterm:
                signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one must not cut the save
            bar.close()
            collector.shutdown()
        return self._finish(interrupted)

    def _finish(self, interrupted: int) -> ckpt.Progress:
        """Last metrics, a final evaluation, ``last.pt``; after Ctrl-C (SIGTERM) exit with
        ``interrupted``, 130 (143)."""
        t, p = self.cfg.train, self.progress
        if p.env_steps > self._last["steps"]:
            self._log_rates()
        evaluated_at = self._next["eval"] - t.eval_every
        if not interrupted and t.eval_every > 0 and p.env_steps > evaluated_at:
            self.evaluate()
        # a run stopped by a signal keeps its buffer for resume=, whatever keep_buffer says
        saved = self.save(buffer=self.cfg.train.keep_buffer or bool(interrupted))
        self.metrics.close()
        shutil.rmtree(self.run_dir / "buffer", ignore_errors=True)
        if self.eval_env is not None:
            self.eval_env.close()
        if interrupted:
            log.warning(
                "interrupted at %d env steps; checkpoint %s saved. Continue with "
                "`vasctk train resume=%s`",
                p.env_steps, saved, self.run_dir,
            )  # fmt: skip
            raise SystemExit(interrupted)
        log.info(
            "trained %d env steps, %d updates, %d episodes in %.0f s -> %s",
            p.env_steps, p.updates, p.episodes, self.metrics.wall_time(), self.run_dir,
        )  # fmt: skip
        self._say_what_the_buffer_costs()
        return p

    def _say_what_the_buffer_costs(self) -> None:
        """The kept replay buffer's size on disk, and how not to keep it."""
        replay = self.ckpt_dir / "replay"
        if not replay.is_dir():
            if not self.cfg.train.keep_buffer:
                log.info("train.keep_buffer=false: no replay buffer kept (resume= starts empty)")
            return
        size = sum(f.stat().st_size for f in replay.rglob("*") if f.is_file())
        log.info(
            "replay buffer kept for resume= in %s: %.0f MB (train.keep_buffer=false drops "
            "it when a run ends; deleting the folder loses nothing else)", replay, size / 1e6,
        )  # fmt: skip
