"""TorchRL face of [`GuidewireEnv`][vasctk.env.core.GuidewireEnv] (passes ``check_env_specs``)."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, OneHot, Unbounded
from torchrl.envs import EnvBase

from ..config.compose import compose
from .make import make_env
from .multi import Env
from .spaces import DiscreteActions


class GuidewireTorchEnv(EnvBase):
    """Observation key ``observation`` (uint8 images or float32 features); one-hot actions
    for the discrete set, [-1, 1]² for the continuous one; ``terminated`` and ``truncated``
    kept apart."""

    def __init__(self, core: Env, device: str | torch.device = "cpu") -> None:
        super().__init__(device=device, batch_size=torch.Size([]))
        self.core = core
        shape = core.observation_shape
        if len(shape) == 3:
            obs_spec = Bounded(low=0, high=1, shape=shape, dtype=torch.uint8, device=device)
        else:
            obs_spec = Unbounded(shape=shape, dtype=torch.float32, device=device)
        # success and progress ride along for episode metrics; policies read "observation" only
        self.observation_spec = Composite(
            observation=obs_spec,
            success=Categorical(n=2, shape=(1,), dtype=torch.bool, device=device),
            progress=Unbounded(shape=(1,), dtype=torch.float32, device=device),
            shape=(),
        )
        self.discrete = isinstance(core.actions, DiscreteActions)
        if isinstance(core.actions, DiscreteActions):
            self.action_spec = OneHot(n=core.actions.n, dtype=torch.int64, device=device)
        else:
            self.action_spec = Bounded(
                low=-1.0, high=1.0, shape=(2,), dtype=torch.float32, device=device
            )
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32, device=device)
        flag = Categorical(n=2, shape=(1,), dtype=torch.bool, device=device)
        self.done_spec = Composite(
            done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=()
        )
        self._seed: int | None = None

    def _obs(self, obs: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(obs, device=self.device)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        obs, info = self.core.reset(seed=self._seed)
        self._seed = None
        false = torch.zeros(1, dtype=torch.bool, device=self.device)
        return TensorDict(
            {
                "observation": self._obs(obs),
                "success": false.clone(),
                "progress": torch.tensor(
                    [info["progress"]], dtype=torch.float32, device=self.device
                ),
                "done": false,
                "terminated": false.clone(),
                "truncated": false.clone(),
            },
            batch_size=(),
            device=self.device,
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        a = tensordict["action"]
        action = int(a.argmax(-1)) if self.discrete else a.detach().cpu().numpy()
        res = self.core.step(action)
        dev = self.device
        term = torch.tensor([res.terminated], device=dev)
        trunc = torch.tensor([res.truncated], device=dev)
        return TensorDict(
            {
                "observation": self._obs(res.observation),
                "success": torch.tensor([bool(res.info["success"])], device=dev),
                "progress": torch.tensor([res.info["progress"]], dtype=torch.float32, device=dev),
                "reward": torch.tensor([res.reward], dtype=torch.float32, device=dev),
                "done": term | trunc,
                "terminated": term,
                "truncated": trunc,
            },
            batch_size=(),
            device=dev,
        )

    def _set_seed(self, seed: int | None) -> None:
        self._seed = seed
        self.core.seed(seed)


def make_torchrl_env(
    overrides: list[str] | tuple[str, ...] = (), device: str | torch.device = "cpu", **groups: str
) -> GuidewireTorchEnv:
    """The TorchRL env from the config tree, as ``gym.make`` builds the Gymnasium one:
    ``make_torchrl_env(obs="state", phantom="fig8")``, or with ``overrides`` for any key
    (``["env.max_steps=200"]``)."""
    return GuidewireTorchEnv(make_env(compose(list(overrides), **groups)), device=device)
