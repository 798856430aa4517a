"""The training runtime: TorchRL collectors feed a replay buffer, the learner updates.

Modes (``train.mode``):

- ``async`` (default, paper Sec. 2.3): the actor runs in its own process(es) with a CPU copy
  of encoder + policy and keeps collecting while the learner updates; every
  ``train.sync_every`` env steps the learner's weights are copied to it.
- ``sync``: collect ``sync_every`` steps, then update, in one process. For debugging.
- ``ray``: the actors are TorchRL Ray collectors, so they can run on other hosts of a Ray
  cluster (``train.ray_address``); needs ``pip install vasctk[ray]``.

[`Trainer`][vasctk.train.trainer.Trainer] builds the run from the ``make_*`` factories of its
parts (run directory, env, agent, replay, demonstrations, collector, schedule) and
[`Trainer.run`][vasctk.train.trainer.Trainer.run] is the loop.
"""

from __future__ import annotations

import logging
import math
import os
import random
import signal
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import TensorDictReplayBuffer
from tqdm import tqdm

from ..algos import Agent, make_agent, resolve_device
from ..config.schema import Config
from ..config.validate import training_problems, validate
from ..env.make import make_env
from ..env.multi import AnatomySetEnv
from ..evaluation import run_episodes, summarize
from ..evaluation.policies import agent_policy
from ..runs import checkpoint as ckpt
from .actor_runtime import resolve_actor_runtime
from .collectors import for_one_robot, learner_threads_for, make_collector
from .demonstrations import demonstration_sources, prefill, pretrain_autoencoder
from .errors import TrainingError
from .host_memory import set_host_memory
from .learner import Learner
from .loggers import make_trackers
from .metrics import EpisodeStats, MetricsWriter, run_tags
from .policy import make_collector_policy
from .replay_buffer import Replay
from .run_dir import RunDirectory
from .schedule import Rates, Schedule

__all__ = ["Trainer", "TrainingError", "learner_threads_for", "seed_everything", "spaces"]

log = logging.getLogger(__name__)


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def spaces(env: Any, cfg: Config) -> tuple[tuple[int, ...], int]:
    """The observation's shape and the action's size (discrete: how many; continuous: 2)."""
    return env.observation_shape, (env.actions.n if cfg.action.kind == "discrete" else 2)


def check_trainable(cfg: Config, resume: bool) -> None:
    """Ranges, choices and what makes a run fail or never learn (a config built by hand was
    never composed), as [`TrainingError`][vasctk.train.errors.TrainingError]."""
    validate(cfg)
    problems = training_problems(cfg, resume=resume)
    if problems:
        raise TrainingError("; ".join(problems))
    try:
        resolve_actor_runtime(cfg.train.actor_runtime)
    except ValueError as e:
        raise TrainingError(str(e)) from None


class Terminated(KeyboardInterrupt):
    """SIGTERM, what SLURM sends on pre-emption or at the time limit: handled as Ctrl-C is
    (last.pt saved, a clean exit), with status 143 (128 + 15)."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise Terminated


class Trainer:
    """One training run in ``run_dir``: new (``resume=False``) or continued."""

    def __init__(self, cfg: Config, run_dir: Path, resume: bool = False) -> None:
        check_trainable(cfg, resume)
        set_host_memory(cfg.train.host_memory)  # before the first large tensor
        if cfg.backend.one_robot():
            cfg = for_one_robot(cfg)
        self.cfg, self.run_dir = cfg, Path(run_dir)
        self.directory = RunDirectory(self.run_dir, resume)  # refuses one holding a run
        seed_everything(cfg.seed)
        self.device = resolve_device(cfg.device)
        # one env in this process: the spaces are read off it, and it evaluates if asked to
        env = make_env(cfg)
        self.obs_shape, self.action_size = spaces(env, cfg)
        # across an anatomy set: its (anatomy, target) pairs, for the demonstrations
        set_pairs = []
        if isinstance(env, AnatomySetEnv):
            set_pairs = [(env.envs[i].phantom.name, t) for i, t in env.pairs]
        self._robot_env = env if cfg.backend.one_robot() else None
        self.eval_env = env if cfg.train.eval_every > 0 or self._robot_env is not None else None
        if self.eval_env is None:
            env.close()
        self.agent: Agent = make_agent(cfg.algo, self.obs_shape, self.action_size, self.device)
        self._say_the_precision()
        self.meta = {
            "algo": cfg.algo.name,
            "obs_shape": list(self.obs_shape),
            "action_size": self.action_size,
        }
        self.replay = Replay(cfg, self.run_dir, self.agent, self.device)
        self.progress = ckpt.Progress()
        if resume:
            self.progress = self.directory.resume(
                self.agent, self.meta, self.replay.buffer, cfg.train.resume_buffer
            )
        resume_at = self.progress.env_steps if resume else None
        self.metrics = MetricsWriter(
            self.run_dir / "metrics.parquet",
            run_tags(cfg),
            trackers=make_trackers(cfg, self.run_dir, resume_at),
            resume_at=resume_at,
        )
        # demonstrations in their own buffer (algo.demo_fraction > 0) are not in checkpoints,
        # so a resumed run reads them again
        if cfg.train.prefill and (not resume or cfg.algo.demo_fraction > 0):
            sources = demonstration_sources(cfg.train.prefill, cfg, self.run_dir, set_pairs)
            self.prefill(sources, fresh=not resume)
        self.learner = Learner(self.agent, self.replay, cfg.algo)
        self.episodes = EpisodeStats(self.metrics)
        self.first_batch_at: float | None = None  # steady-state timing (benchmarks)

    @property
    def buffer(self) -> TensorDictReplayBuffer:
        return self.replay.buffer

    @property
    def demo_buffer(self) -> TensorDictReplayBuffer | None:
        return self.replay.demo_buffer

    def _say_the_precision(self) -> None:
        precision = getattr(self.agent.encoder, "precision", None)  # pixel networks only
        if precision is not None:
            log.info(
                "learner on %s, pixel networks in %s%s", self.device, precision,
                " (algo.precision=auto)" if self.cfg.algo.precision == "auto" else "",
            )  # fmt: skip

    def prefill(self, sources: list[tuple[Config, str]], fresh: bool = True) -> int:
        """Recorded transitions into the replay (``train.prefill``), then, for a fresh run,
        ``algo.pretrain_ae_steps`` auto-encoder updates on them (a resumed run restored the
        pre-trained auto-encoder from its checkpoint)."""
        n = prefill(sources, self.cfg, self.replay, self.action_size, self.metrics, fresh)
        steps = self.cfg.algo.ae_pretraining_steps() if fresh else 0
        if steps and n:
            pretrain_autoencoder(self.agent, self.replay, steps, self.cfg.algo.batch_size,
                                 self.metrics)  # fmt: skip
        return n

    def save(self, periodic: bool = False, buffer: bool = True) -> Path:
        """``last.pt`` (and with ``periodic`` a step checkpoint); with ``buffer`` the replay
        buffer beside it; without, any saved buffer is deleted and ``last.pt`` says so."""
        self.progress.wall_time = self.metrics.wall_time()
        kept = self.replay.buffer if buffer else None
        return self.directory.save(self.agent, self.progress, self.meta, kept, periodic)

    def evaluate(self) -> dict[str, float]:
        """Deterministic episodes on fixed seeds (argmax / mean action), phase ``eval``; the
        best so far (success, then reward) is ``best.pt``."""
        assert self.eval_env is not None, "train.eval_every=0: this run has no eval env"
        policy = agent_policy(self.agent, discrete=self.cfg.action.kind == "discrete")
        seeds = [self.cfg.eval.seed + i for i in range(self.cfg.train.eval_episodes)]
        summary = summarize(run_episodes(self.eval_env, policy, seeds))
        self.metrics.log(self.progress.env_steps, "eval", summary)
        score = (summary["success_rate"], summary["total_reward"])
        if score > tuple(self.progress.best_score):
            self.progress.best_score = score
            self.directory.save_best(self.agent, self.progress, self.meta)
        return summary

    # ------------------------------------------------------------------ the loop

    def run(self) -> ckpt.Progress:
        """Collect and learn to ``train.total_steps``; Ctrl-C or SIGTERM saves ``last.pt``
        and exits 130 or 143."""
        t, p = self.cfg.train, self.progress
        if p.env_steps >= t.total_steps:
            log.info(
                "run already has %d of %d env steps; nothing to do", p.env_steps, t.total_steps
            )
            return p
        in_main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main else None
        try:
            return self._loop(handles_sigterm=in_main)
        finally:
            if in_main:
                signal.signal(signal.SIGTERM, previous)

    def _loop(self, handles_sigterm: bool) -> ckpt.Progress:
        t, p = self.cfg.train, self.progress
        collector, policy = self._start_actor()
        self.schedule, self.rates = Schedule(t, p.env_steps), Rates(p.env_steps, p.updates)
        bar = tqdm(total=t.total_steps, initial=p.env_steps, desc=f"train {self.cfg.algo.name}",
                   unit="step", disable=not t.progress, dynamic_ncols=True)  # fmt: skip
        interrupted = 0  # the exit status after a signal
        try:
            for batch in collector:
                if self.first_batch_at is None:
                    self.first_batch_at = time.perf_counter()
                n = batch.numel()
                p.env_steps += n
                self.replay.store(batch.reshape(-1))
                p.episodes += self.episodes.record(batch, p.env_steps)
                p.updates += self.learner.learn(n)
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

    def _start_actor(self) -> tuple[Any, Any]:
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
        collector = make_collector(cfg, policy, frames, self._robot_env)
        collector.set_seed(cfg.seed + p.env_steps)
        if t.learner_threads > 0:
            torch.set_num_threads(t.learner_threads)
        elif t.mode != "sync" and self.device.type == "cpu":
            torch.set_num_threads(learner_threads_for(t, os.cpu_count() or 1))
        return collector, policy

    def _log_train(self) -> dict[str, float]:
        """A train row: env steps/s and updates/s since the last row, mean losses, the last
        10 episodes' means; returns it."""
        p = self.progress
        sps, ups = self.rates.read(p.env_steps, p.updates)
        values = {"steps_per_s": sps, "updates_per_s": ups}
        values.update(self.learner.mean_losses())
        values.update(self.episodes.last10())
        self.metrics.log(p.env_steps, "train", values)
        self.metrics.flush()
        return values

    def _periodic(self, bar: tqdm) -> None:
        """Logging, evaluation and checkpoints, each when its interval has passed."""
        steps = self.progress.env_steps
        if self.schedule.due("log", steps):
            row = self._log_train()
            reward, success = row.get("mean_reward_last10"), row.get("success_rate_last10")
            bar.set_postfix(
                steps_s=f"{row['steps_per_s']:.0f}",
                upd_s=f"{row['updates_per_s']:.0f}",
                R10=f"{reward:.0f}" if reward is not None else "-",
                succ10=f"{success:.0%}" if success is not None else "-",
            )
        if self.schedule.due("eval", steps):
            s = self.evaluate()
            log.info(
                "eval at %d steps: success %.0f%%, reward %.1f, progress %.2f",
                steps, 100 * s["success_rate"], s["total_reward"], s["progress"],
            )  # fmt: skip
        if self.schedule.due("checkpoint", steps):
            self.save(periodic=True)
            self.metrics.flush()

    def _finish(self, interrupted: int) -> ckpt.Progress:
        """Last metrics, a final evaluation, ``last.pt``; after Ctrl-C (SIGTERM) exit with
        ``interrupted``, 130 (143)."""
        t, p = self.cfg.train, self.progress
        if p.env_steps > self.rates.env_steps:
            self._log_train()
        if not interrupted and t.eval_every > 0 and p.env_steps > self.schedule.last("eval"):
            self.evaluate()
        # a run stopped by a signal keeps its buffer for resume=, whatever keep_buffer says
        saved = self.save(buffer=t.keep_buffer or bool(interrupted))
        self.metrics.close()
        self.directory.remove_scratch()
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
        self.directory.say_what_the_buffer_costs(t.keep_buffer)
        return p
