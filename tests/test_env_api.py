import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from torchrl.envs.utils import check_env_specs

from vasctk import ENV_ID
from vasctk.config.compose import compose
from vasctk.env.backends import episodes_held
from vasctk.env.gym_env import GuidewireGymEnv
from vasctk.env.make import make_env
from vasctk.env.torchrl_env import GuidewireTorchEnv, make_torchrl_env

from .conftest import slow


@pytest.mark.parametrize("overrides", [["obs=image"], ["obs=state", "action=continuous"]])
def test_torchrl_env_passes_check_env_specs(overrides):
    env = GuidewireTorchEnv(make_env(compose(overrides)))
    check_env_specs(env)
    td = env.rollout(3)
    assert td["next", "reward"].shape == (3, 1)


@pytest.mark.parametrize("overrides", [["obs=image"], ["obs=state", "action=continuous"]])
def test_gymnasium_env_passes_check_env(overrides):
    check_env(GuidewireGymEnv(make_env(compose(overrides))), skip_render_check=True)


def test_gymnasium_env_gives_8_bit_images_for_pixel_pipelines():
    # Stable-Baselines3's CnnPolicy and most pixel pipelines expect 0-255 images
    env = GuidewireGymEnv(make_env(compose(["obs=image", "obs.image_size=48"])), pixel_max=255)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.high.max() == 255 and set(np.unique(obs)) == {0, 255}
    with pytest.raises(ValueError, match="pixel_max=7"):
        GuidewireGymEnv(make_env(compose(["obs=image", "obs.image_size=48"])), pixel_max=7)


def test_gymnasium_id_is_registered():
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2, 140, 140) and obs.dtype == np.uint8
    assert set(np.unique(obs)) <= {0, 1}
    env.close()


def test_import_vasctk_registers_the_id_and_config_choices_pass_as_keywords():
    """In a fresh interpreter, ``import vasctk`` alone registers the id; config groups and
    the env's own keys pass as keyword arguments, any other key as ``overrides``; the env's
    ``max_steps`` is the one episode limit (the spec sets none)."""
    code = (
        "import gymnasium as gym, vasctk\n"
        "env = gym.make('vasctk/GuidewireNav-v0', obs='state', phantom='fig8', max_steps=5,\n"
        "               end_on_unsafe=True, overrides=['env.start_min_px=11'])\n"
        "assert env.unwrapped.core.termination.end_on_unsafe\n"
        "obs, _ = env.reset(seed=0)\n"
        "steps = 0\n"
        "while True:\n"
        "    obs, r, term, trunc, info = env.step(0)\n"
        "    steps += 1\n"
        "    if term or trunc: break\n"
        "spec = gym.spec('vasctk/GuidewireNav-v0')\n"
        "print(env.unwrapped.core.phantom.name, obs.shape, steps, spec.max_episode_steps)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=slow(120))  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    fields = res.stdout.strip().splitlines()[-1].split()
    assert fields[0] == "fig8" and fields[1] == "(12,)", res.stdout
    # pushing on: the env's own limit ends it, and the spec adds no second one
    assert int(fields[2]) == 5 and fields[3] == "None"
    long = gym.make(ENV_ID, obs="state", max_steps=320)
    long.reset(seed=0)
    ends = [long.step(5 * (i % 2))[2:4] for i in range(320)]  # in and out, near the start
    long.close()
    assert not any(any(e) for e in ends[:-1]) and ends[-1] == (False, True)
    with pytest.raises(Exception, match="obz"):
        gym.make(ENV_ID, obz="state")
    with pytest.raises(ValueError, match="not both"):
        GuidewireGymEnv(make_env(compose(["obs=state"])), obs="state")


def test_the_torchrl_env_is_one_line_from_the_config_tree():
    env = make_torchrl_env(obs="state", overrides=["env.max_steps=5"])
    assert env.observation_spec["observation"].shape == (12,)
    forward = env.action_spec.zero()
    forward[0] = 1  # push on: only the episode limit, which came through the override, ends it
    td = env.rollout(10, policy=lambda td: td.set("action", forward.clone()))
    assert td.shape[0] == 5
    env.close()


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "vasctk.cli", *args],
        capture_output=True,
        text=True,
        timeout=slow(120),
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


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("algo.batch_size=0", "algo.batch_size=0 is out of range: it must be >= 1"),
        ("algo.gamma=2", "algo.gamma=2.0 is out of range: it must be >= 0 and < 1"),
        ("env.force_threshold=-1", "env.force_threshold=-1.0 is out of range"),
        ("train.total_steps=-5", "train.total_steps=-5 is out of range"),
        ("eval.episodes=0", "eval.episodes=0 is out of range"),
        ("phantom.plate_width_mm=-150", "phantom.plate_width_mm=-150.0 is out of range"),
        ("phantom.plate_width_mm=0", "phantom.plate_width_mm=0.0 is out of range"),
    ],
)
def test_a_value_out_of_range_fails_at_start_naming_key_and_range(override, message):
    from vasctk.config.validate import ConfigError

    with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
        compose([override])


def test_the_cli_refuses_a_value_out_of_range_with_status_2(tmp_path):
    res = run_cli("train", "algo.batch_size=0", f"hydra.run.dir={tmp_path / 'run'}")
    assert res.returncode == 2, res.stderr
    out = res.stdout + res.stderr
    assert "algo.batch_size=0 is out of range: it must be >= 1" in out
    assert "Traceback" not in out
    assert not (tmp_path / "run" / "metrics.parquet").exists()


def test_a_run_reloads_the_values_it_saved_not_todays_conf(tmp_path):
    # a run's config.yaml is what it ran with; a preset edited later must not change it
    import yaml
    from omegaconf import OmegaConf

    from vasctk.config.compose import compose_node
    from vasctk.runs.artifacts import load_run_config

    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(["phantom=fork"]))
    saved = OmegaConf.create(OmegaConf.to_container(compose_node(["phantom=fork"])))
    saved.env.max_steps = 77  # "the preset at the time"
    saved.backend.wire.pop("distal_length")  # a key added to vasctk after the run
    (tmp_path / "config.yaml").write_text(OmegaConf.to_yaml(saved))
    cfg = load_run_config(tmp_path)
    assert cfg.env.max_steps == 77 and cfg.phantom.name == "fork"
    assert cfg.backend.wire.distal_length == compose([]).backend.wire.distal_length
    # what the command overrides wins, group switches included
    cfg = load_run_config(tmp_path, ["env.max_steps=90", "eval=split", "eval.episodes=2"])
    assert cfg.env.max_steps == 90 and cfg.eval.name == "split" and cfg.eval.episodes == 2


def test_the_config_and_the_command_line_load_no_simulator_camera_or_torch():
    """Config is a leaf: composing and `vasctk --help` need neither PyBullet, OpenCV nor
    torch (they load when an env or a learner is built)."""
    code = (
        "import sys, vasctk.config.compose, vasctk.cli\n"
        "print(sorted(m for m in ('pybullet', 'cv2', 'torch') if m in sys.modules))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=slow(60))  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip() == "[]", res.stdout


def test_each_backend_config_answers_for_itself_what_the_env_and_trainer_ask():
    """Capabilities, not names: the env, the trainer and the commands ask these."""
    sim = compose([]).backend
    assert sim.simulated_wire() is sim.wire and not sim.one_robot()
    assert not sim.calibrated_phantom() and episodes_held(sim) is None
    assert sim.calibration_folder() is None
    robot = compose(["backend=serial", "backend.camera=cam.mp4", "backend.calibration=cal"])
    robot = robot.backend
    assert robot.one_robot() and robot.calibrated_phantom()
    assert robot.simulated_wire() is None and robot.camera_source() == "cam.mp4"
    assert robot.calibration_folder() == "cal"
    replay = compose(["backend=replay"]).backend
    assert episodes_held(replay) is None and replay.camera_source() == ""


def test_the_env_runs_on_the_parts_it_is_given():
    """make_env builds the parts; a user may hand GuidewireEnv parts of their own."""
    from functools import partial

    from vasctk.env.core import GuidewireEnv, Termination
    from vasctk.env.rewards import Reward
    from vasctk.env.spaces import make_actions, make_observation
    from vasctk.phantoms.tracking import PathTracker

    class Tick:
        name = "tick"

        def __call__(self, prev, cur) -> float:
            return 1.0 + cur.progress

    cfg = compose(["phantom=straight", "obs=state"])
    built = make_env(cfg)
    assert isinstance(built.termination, Termination)
    assert built.termination.max_steps == cfg.env.max_steps
    assert [t.name for t in built.reward.terms] == ["sparse", "dense", "safe"]
    env = GuidewireEnv(
        built.phantom,
        built.backend,
        actions=make_actions(cfg.action, cfg.env.action_interval),
        reward=Reward([Tick()]),
        termination=Termination(max_steps=3, force_threshold=1.0, end_on_unsafe=False),
        tracker_for=partial(PathTracker, built.phantom, target_radius_px=0.01),
        observation_for=partial(make_observation, cfg.obs, built.phantom),
        env=cfg.env,
    )
    env.reset(seed=0)
    results = [env.step(0) for _ in range(3)]
    assert [r.truncated for r in results] == [False, False, True]
    assert all(r.reward == 1.0 + r.info["progress"] and r.info["reward_tick"] for r in results)
    assert env.tracker.target_radius_mm == pytest.approx(0.01 * 150 / 140)
    env.close()


def test_each_command_has_its_own_node_and_the_experiment_holds_none_of_them():
    from dataclasses import fields

    from vasctk.cli import COMMANDS, USAGE
    from vasctk.config.schema import Config

    experiment = {f.name: f for f in fields(Config)}
    arguments = {"run", "video", "policy", "episodes", "out", "resume", "prefill", "rollout"}
    assert not set(experiment) & (arguments | {"emulator", "calibrate"})
    for cmd in COMMANDS:
        assert f"  {cmd.name} " in USAGE
        # the commands that run an experiment extend it; the others compose their node alone
        assert issubclass(cmd.schema, Config) == cmd.run_dir, cmd.name
        # no command redefines an experiment key (its default or type would differ per command)
        for f in fields(cmd.schema):
            if f.name in experiment:
                ours = (f.type, f.default, f.default_factory)
                theirs = experiment[f.name]
                assert ours == (theirs.type, theirs.default, theirs.default_factory), f.name
    # the commands that read results take Hydra-style keys too, a typo named
    res = run_cli("export", "rn=somewhere")
    assert res.returncode == 2 and "Key 'rn' not in 'ExportCommand'" in res.stderr
    res = run_cli("report", "--help")
    assert (
        res.returncode == 0
        and "archive=False" in res.stdout
        and "usage: vasctk report" in res.stdout
    )


@pytest.mark.parametrize("obs", ["state", "image"])
def test_render_draws_the_plate_wire_and_target_whatever_the_observation(obs):
    env = gym.make(ENV_ID, obs=obs, phantom="fork", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(0)
    img = env.render()
    env.close()
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert {(90, 90, 90), (255, 60, 60), (60, 220, 60)} <= colours


def test_a_command_runs_through_hydra_without_touching_sys_argv(tmp_path, monkeypatch, capsys):
    """In process, as a notebook or a launcher calls it: the command line reaches Hydra as
    arguments, and sys.argv is left as it was."""
    from vasctk.cli import main

    monkeypatch.chdir(tmp_path)
    before = list(sys.argv)
    assert main(["phantom", "show", "phantom=fork", f"out={tmp_path / 'fork.png'}"]) == 0
    assert sys.argv == before and (tmp_path / "fork.png").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fork.png"]  # no run folder


def test_a_one_job_command_sweeps_when_asked_without_hydras_warning(tmp_path):
    """`vasctk eval` runs one job (its primary config says hydra.mode=RUN), and `-m` still
    sweeps, without Hydra's warning that -m overrides the command's mode."""
    res = run_cli("eval", "-m", "policy=forward,random", "phantom=straight", "obs=state",
                  "eval.episodes=1", f"hydra.sweep.dir={tmp_path}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_dir()) == ["0", "1"]
    assert "Warning" not in res.stderr, res.stderr[-2000:]


def test_an_experiment_commands_switch_takes_true_or_false_and_nothing_is_written(tmp_path):
    res = run_cli("eval", "policy=expert", "video=yes", f"hydra.run.dir={tmp_path / 'run'}")
    assert res.returncode == 2 and "video=yes: use true or false" in res.stderr, res.stderr
    assert not (tmp_path / "run").exists()
