"""The learner's side of the loop: ``algo.updates_per_step`` updates per collected env step
(fractions carried over), each on a minibatch of the replay, its losses averaged between
train rows."""

from __future__ import annotations

import torch

from ..algos import Agent
from ..config.schema import ContinuousSACConfig, DiscreteSACConfig
from .replay_buffer import Replay


class Learner:
    def __init__(
        self, agent: Agent, replay: Replay, algo: DiscreteSACConfig | ContinuousSACConfig
    ) -> None:
        self.agent, self.replay, self.algo = agent, replay, algo
        self._credit = 0.0
        self._loss_sums: dict[str, torch.Tensor] = {}  # summed on the learner's device
        self._loss_count = 0

    def learn(self, new_steps: int) -> int:
        """The updates ``new_steps`` collected steps earn, once the replay is ready; returns
        how many ran."""
        if not self.replay.ready():
            return 0
        self._credit += new_steps * self.algo.updates_per_step
        n_updates = int(self._credit)
        self._credit -= n_updates
        for _ in range(n_updates):
            out = self.agent.update(self.replay.sample())
            for k, v in out.items():
                self._loss_sums[k] = self._loss_sums[k] + v if k in self._loss_sums else v
            self._loss_count += 1
        return n_updates

    def mean_losses(self) -> dict[str, float]:
        """Each loss's mean over the updates since the last call."""
        means = {k: float(v) / self._loss_count for k, v in self._loss_sums.items()}
        self._loss_sums, self._loss_count = {}, 0
        return means
