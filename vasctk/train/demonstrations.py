"""Demonstrations: recorded episodes (a recording folder, or the scripted expert's, recorded
into the run's ``demonstrations/`` once) re-rendered under the run's observation and reward,
put into the replay (``train.prefill``), and the auto-encoder pre-trained on them
(``algo.pretrain_ae_steps``)."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from tensordict import TensorDict, TensorDictBase

from ..algos import Agent
from ..config.schema import Config, ReplayBackendConfig
from ..env.make import make_env
from ..evaluation.policies import scripted
from ..evaluation.recorder import record
from ..recordings import RecordingError
from ..recordings.format import read_index
from ..recordings.replay import ReplayBackend
from .errors import TrainingError
from .metrics import MetricsWriter
from .replay_buffer import Replay

log = logging.getLogger(__name__)


class RecordedTransitions:
    """Every recorded episode replayed through the env under ``cfg``'s obs and reward
    presets (so a recording made at another image size or reward still fits); iterating
    yields one dict of stacked transitions per episode: obs, action, reward, next_obs,
    terminated, done. Episodes that cannot be read are skipped with a warning and counted
    in ``skipped``."""

    def __init__(self, cfg: Config, path: str) -> None:
        self.cfg, self.path = cfg, str(path)
        self.skipped = 0

    def __iter__(self) -> Iterator[dict[str, np.ndarray]]:
        cfg = self.cfg
        env = make_env(dataclasses.replace(cfg, backend=ReplayBackendConfig(path=self.path)))
        backend = env.backend
        assert isinstance(backend, ReplayBackend)
        keys = ("obs", "action", "reward", "next_obs", "terminated", "done")
        try:
            for k in range(len(backend.recording)):
                backend.pin(k)
                try:
                    obs, _ = env.reset()
                except RecordingError as e:
                    self.skipped += 1
                    log.warning("prefill: skipping %s (%d skipped so far)", e, self.skipped)
                    continue
                rows: dict[str, list] = {key: [] for key in keys}
                assert backend.episode is not None  # the pinned one, after the reset
                for a in backend.episode.arrays["action"]:
                    action = int(a) if cfg.action.kind == "discrete" else np.asarray(a, np.float32)
                    res = env.step(action)
                    for key, v in zip(
                        keys,
                        (obs, action, res.reward, res.observation, res.terminated,
                         res.terminated or res.truncated),
                        strict=True,
                    ):  # fmt: skip
                        rows[key].append(v)
                    obs = res.observation
                    if res.terminated or res.truncated:
                        break
                yield {key: np.asarray(v) for key, v in rows.items()}
        finally:
            env.close()


def demonstration_sources(
    spec: str, cfg: Config, run_dir: Path, set_pairs: list[tuple[str, int]]
) -> list[tuple[Config, str]]:
    """``train.prefill=expert:N``: N episodes of the scripted expert, recorded once into the
    run's ``demonstrations/`` (a resumed run reads the same ones), on seeds 500 000 +
    ``seed`` · 1 000 onwards, apart from the evaluation seeds; any other value is the
    path of a recording. Across an anatomy set (``set_pairs``: its (anatomy, target) pairs)
    the N episodes go to pairs of the set drawn at random (seeded), each pair's in a folder
    of its own (a recording is of one phantom and target). Returns (config, folder) pairs."""
    if not spec.startswith("expert:"):
        return [(cfg, spec)]
    try:
        episodes = int(spec.split(":", 1)[1])
    except ValueError:
        episodes = 0
    if episodes < 1:
        raise TrainingError(
            f"train.prefill='{spec}': give the number of expert episodes, e.g. "
            "train.prefill=expert:20"
        )
    out = run_dir / "demonstrations"
    if not set_pairs:
        _record_expert(cfg, out, episodes, 500_000 + 1_000 * cfg.seed, progress=True)
        return [(cfg, str(out))]
    drawn = np.random.default_rng(500_000 + cfg.seed).integers(len(set_pairs), size=episodes)
    sources = []
    for k in sorted(set(drawn.tolist())):
        name, target = set_pairs[k]
        pair = replace(cfg, phantom=replace(cfg.phantom, name=name, target=target))
        folder = out / f"{name}-target{target}"
        seeds = 600_000 + 100_000 * cfg.seed + 100 * k
        _record_expert(pair, folder, int((drawn == k).sum()), seeds, progress=False)
        sources.append((pair, str(folder)))
    return sources


def _record_expert(cfg: Config, out: Path, episodes: int, seed: int, progress: bool) -> None:
    have = len(read_index(out)) if (out / "index.jsonl").exists() else 0
    if have < episodes:  # a run stopped while recording goes on where it stopped
        log.info("prefill: recording %d expert episodes into %s", episodes - have, out)
        expert = scripted("expert", cfg.action.kind == "discrete")
        record(replace(cfg, seed=seed + have), out, expert, episodes - have, progress)


def prefill(
    sources: list[tuple[Config, str]],
    cfg: Config,
    replay: Replay,
    action_size: int,
    metrics: MetricsWriter,
    fresh: bool = True,
) -> int:
    """Recorded transitions (re-rendered under this run's obs and reward) into the replay
    buffer, or with ``algo.demo_fraction`` > 0 into a demonstration buffer of their own.
    A resumed run (``fresh=False``) reads them again only into the demonstration buffer: the
    normaliser, restored from the checkpoint, has seen them already. Returns the number of
    transitions."""
    readers = [RecordedTransitions(c, path) for c, path in sources]
    demos: list[TensorDictBase] = []
    n = episodes = 0
    discrete = cfg.action.kind == "discrete"
    for ep in (ep for transitions in readers for ep in transitions):
        action = torch.as_tensor(ep["action"])
        if discrete:
            action = F.one_hot(action.long(), action_size)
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
        if cfg.algo.demo_fraction > 0:
            demos.append(replay.transitions(td, observe=fresh))
        else:
            replay.store(td)
        n, episodes = n + steps, episodes + 1
    if demos:
        replay.keep_demonstrations(demos)
    skipped = sum(t.skipped for t in readers)
    where = sources[0][1] if len(sources) == 1 else f"{len(sources)} recordings"
    log.info(
        "prefill: %d transitions from %d episodes of %s (%d damaged episodes skipped)",
        n, episodes, where, skipped,
    )  # fmt: skip
    metrics.log(0, "prefill", {"transitions": n, "episodes": episodes,
                               "skipped_episodes": skipped})  # fmt: skip
    return n


def pretrain_autoencoder(
    agent: Agent, replay: Replay, steps: int, batch_size: int, metrics: MetricsWriter
) -> None:
    """``steps`` auto-encoder updates on the demonstrations (their own buffer, else the
    replay buffer they were put into)."""
    source = replay.demo_buffer if replay.demo_buffer is not None else replay.buffer
    for i in range(steps):
        batch = source.sample(batch_size)
        obs = batch["observation"].to(replay.device)
        loss = agent.pretrain_autoencoder(obs)
        if i % 50 == 0 or i == steps - 1:
            metrics.log(i, "pretrain", {"reconstruction": loss})
    log.info("pre-trained the auto-encoder for %d steps (loss %.4f)", steps, loss)
