"""Worker-process plumbing for the collectors: the env factory a collector's worker calls,
which pins torch to one thread, leaves Ctrl-C to the learner and dies with it."""

from __future__ import annotations

import ctypes
import os
import signal
import sys
from typing import TYPE_CHECKING

import torch
from torchrl.envs import Compose, EnvBase, RewardSum, StepCounter, TransformedEnv

from ..env.make import make_env
from ..env.torchrl_env import GuidewireTorchEnv

if TYPE_CHECKING:
    from ..config.schema import Config
    from ..env.multi import Env


def _die_with(parent_pid: int) -> None:
    """End this worker the moment the learner's process ends, even by SIGKILL: without it a
    killed trainer's actor process ran on for several seconds, stepping a simulator (or a
    robot) nobody reads (Linux only: prctl's parent-death signal)."""
    if not sys.platform.startswith("linux"):
        return

    pr_set_pdeathsig = 1
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGKILL))
    try:  # the parent may have died before the call above
        os.kill(parent_pid, 0)
    except ProcessLookupError:
        os._exit(1)


class EnvFactory:
    """A picklable ``create_env_fn`` for TorchRL collectors, in this process or in workers.

    In a worker process it pins torch to one thread (several workers on few cores would
    otherwise oversubscribe them) and leaves Ctrl-C to the learner, which stops the
    collector and saves a checkpoint.
    """

    def __init__(
        self, cfg: Config, seed: int, main_pid: int | None = None, env: Env | None = None
    ) -> None:
        # ``env``: an env already built in this process (sync mode), used instead of a new
        # one; a real robot can only be driven through one connection
        self.cfg, self.seed, self.main_pid, self.env = cfg, seed, main_pid, env

    def __call__(self) -> EnvBase:
        if self.main_pid is not None and os.getpid() != self.main_pid:
            torch.set_num_threads(1)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            _die_with(self.main_pid)
        env = GuidewireTorchEnv(self.env if self.env is not None else make_env(self.cfg))
        env.set_seed(self.seed)
        return TransformedEnv(env, Compose(StepCounter(), RewardSum()))
