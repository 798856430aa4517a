"""The learner's replay: the buffer of collected transitions (on disk or in memory), the
demonstrations' own buffer beside it, the k-step layout both keep, and the minibatch."""

from __future__ import annotations

import shutil
from pathlib import Path

import torch
from tensordict import TensorDictBase
from torchrl.data import LazyMemmapStorage, LazyTensorStorage, TensorDictReplayBuffer
from typing_extensions import assert_never  # typing's from Python 3.11

from ..algos import Agent, Batch
from ..algos.returns import n_step_targets
from ..config.schema import Config

BUFFER_KEYS = [
    "observation",
    "action",
    ("next", "observation"),
    ("next", "reward"),
    ("next", "terminated"),
    ("next", "done"),
]
N_STEP_KEYS = [*BUFFER_KEYS, ("next", "discount")]


def make_buffer(cfg: Config, run_dir: Path) -> TensorDictReplayBuffer:
    """An empty buffer of ``algo.buffer_size`` transitions in ``train.buffer_storage``."""
    size = cfg.algo.buffer_size
    storage: LazyMemmapStorage | LazyTensorStorage
    match cfg.train.buffer_storage:
        case "memmap":
            # a working copy only: the checkpoint keeps the buffer in checkpoints/replay
            scratch = run_dir / "buffer"
            shutil.rmtree(scratch, ignore_errors=True)
            storage = LazyMemmapStorage(size, scratch_dir=str(scratch), device="cpu")
        case "memory":
            storage = LazyTensorStorage(size, device="cpu")
        case _:
            assert_never(cfg.train.buffer_storage)
    # no batch size here: each sample names its own (a batch may be split with demonstrations)
    return TensorDictReplayBuffer(storage=storage)


class Replay:
    """What the learner samples from: collected transitions in ``buffer`` and, with
    ``algo.demo_fraction`` > 0, demonstrations in ``demo_buffer``, which new experience never
    flushes (they are not in checkpoints: a resumed run reads them again)."""

    def __init__(self, cfg: Config, run_dir: Path, agent: Agent, device: torch.device) -> None:
        self.algo, self.agent, self.device = cfg.algo, agent, device
        self.buffer = make_buffer(cfg, run_dir)
        self.demo_buffer: TensorDictReplayBuffer | None = None

    def ready(self) -> bool:
        """Updates begin once the buffer holds ``algo.learning_starts`` (and a batch)."""
        return len(self.buffer) >= max(self.algo.learning_starts, self.algo.batch_size)

    def transitions(self, transitions: TensorDictBase, observe: bool = True) -> TensorDictBase:
        """Time-ordered transitions of one worker as the buffer keeps them: k-step
        transitions with ``algo.n_step`` > 1. Their observations update the normaliser."""
        a = self.algo
        if observe:
            self.agent.observe(transitions["observation"])
        if a.n_step > 1:
            td = transitions.select(*BUFFER_KEYS).clone()
            return n_step_targets(td, a.n_step, a.gamma).select(*N_STEP_KEYS)
        return transitions.select(*BUFFER_KEYS)

    def store(self, transitions: TensorDictBase) -> None:
        self.buffer.extend(self.transitions(transitions))

    def keep_demonstrations(self, demos: list[TensorDictBase]) -> None:
        """Demonstrations (already in the buffer's layout) into a buffer of their own."""
        n = sum(td.shape[0] for td in demos)
        self.demo_buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(n, device="cpu"))
        self.demo_buffer.extend(torch.cat(demos))

    def _pinned(self, td: TensorDictBase) -> TensorDictBase:
        """For a GPU learner the sample in page-locked memory: only from there is the
        ``non_blocking`` copy in ``Batch.from_tensordict`` queued on the GPU's stream; from
        pageable memory the host waits for it."""
        return td.pin_memory() if self.device.type == "cuda" else td

    def sample(self) -> Batch:
        """A minibatch; with a demonstration buffer, ``algo.demo_fraction`` of it comes from
        the demonstrations (marked, for the behaviour-cloning term)."""
        a = self.algo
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
