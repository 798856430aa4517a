import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from torchrl.envs.utils import check_env_specs

from vasctk.config.compose import compose
from vasctk.env.core import make_env
from vasctk.env.gym_env import ENV_ID, GuidewireGymEnv
from vasctk.env.torchrl_env import GuidewireTorchEnv


@pytest.mark.parametrize("overrides", [["obs=image"], ["obs=state", "action=continuous"]])
def test_torchrl_env_passes_check_env_specs(overrides):
    env = GuidewireTorchEnv(make_env(compose(overrides)))
    check_env_specs(env)
    td = env.rollout(3)
    assert td["next", "reward"].shape == (3, 1)


@pytest.mark.parametrize("overrides", [["obs=image"], ["obs=state", "action=continuous"]])
def test_gymnasium_env_passes_check_env(overrides):
    check_env(GuidewireGymEnv(make_env(compose(overrides))), skip_render_check=True)


def test_gymnasium_id_is_registered():
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2, 140, 140) and obs.dtype == np.uint8
    assert set(np.unique(obs)) <= {0, 1}
    env.close()


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "vasctk.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_unknown_config_key_fails_naming_it():
    res = run_cli("phantom", "show", "reward.bonuss=3")
    assert res.returncode != 0
    assert "bonuss" in res.stderr


def test_wrong_type_fails_naming_key():
    res = run_cli("phantom", "show", "env.max_steps=lots")
    assert res.returncode != 0 and "max_steps" in res.stderr


def test_phantom_show_writes_png(tmp_path):
    out = tmp_path / "fig8.png"
    res = run_cli("phantom", "show", "phantom=fig8", f"out={out}")
    assert res.returncode == 0, res.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_command_without_its_action_prints_usage_and_fails():
    res = run_cli("robot")
    assert res.returncode == 2 and "usage: vasctk robot emulate|calibrate|check" in res.stderr
    res = run_cli("nonsense")
    assert res.returncode == 2 and "unknown command 'nonsense'" in res.stderr


def test_cfg_job_prints_composed_config():
    res = run_cli("train", "--cfg", "job", "reward=dense", "seed=3")
    assert res.returncode == 0, res.stderr
    assert "seed: 3" in res.stdout and "name: dense" in res.stdout


def test_anatomy_set_env_visits_every_anatomy_and_target():
    from vasctk.env.multi import AnatomySetEnv

    env = make_env(compose(["phantom.name=set:val", "phantom.set_order=cycle", "obs=state",
                            "action=continuous"]))  # fmt: skip
    assert isinstance(env, AnatomySetEnv)
    seen = set()
    for _ in range(len(env.pairs)):
        _, info = env.reset()
        seen.add((info["anatomy"], info["target"]))
    assert seen == {(env.envs[i].phantom.name, t) for i, t in env.pairs}
    assert {a for a, _ in seen} == {"proc100", "proc101"}
    check_env_specs(GuidewireTorchEnv(env))
    env.close()
