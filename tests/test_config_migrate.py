"""Runs saved under the old flat reward keys still load, with the same reward as then."""

import shutil
from pathlib import Path

import pytest
import torch

from vasctk.config.compose import compose
from vasctk.config.validate import ConfigError
from vasctk.env.make import force_threshold
from vasctk.runs.artifacts import load_run_config

# a run of 2026-12-16, saved with `reward.safe=True reward.safe_penalty=5.0` on top of the
# old flat `reward=path_following` (switches sparse/dense/safe/path_following, pf_* constants)
OLD_RUN = (
    Path(__file__).resolve().parents[1]
    / "docs/results/fig1_continuous_safe/runs/sac-none-path_following-fig1-state-seed0"
)


def _copy(tmp_path: Path, with_saved_config: bool) -> Path:
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    shutil.copy(OLD_RUN / ".hydra" / "overrides.yaml", run / ".hydra" / "overrides.yaml")
    if with_saved_config:
        shutil.copy(OLD_RUN / "config.yaml", run / "config.yaml")
    return run


@pytest.mark.parametrize("with_saved_config", [True, False])
def test_an_old_run_reloads_its_reward_in_todays_keys(tmp_path, with_saved_config):
    saved = (OLD_RUN / "config.yaml").read_text()
    assert "safe_penalty: 5.0" in saved and "path_following: true" in saved  # the old keys
    cfg = load_run_config(_copy(tmp_path, with_saved_config))
    # the old reward summed sparse, dense, safe, path_following in that order, each if on
    assert cfg.reward.terms == ["safe", "path_following"]
    assert cfg.reward.safe.penalty == 5.0
    assert cfg.reward.path_following.scale == 0.1 and cfg.reward.path_following.goal == 50.0
    assert force_threshold(cfg) == 7e-4 and cfg.env.target_radius_px == 5.0
    # what the preset gives today is the same reward
    assert cfg.reward == compose(["experiment=fig1_continuous"]).reward


def test_an_unknown_or_repeated_term_is_refused_at_start_naming_the_choices():
    with pytest.raises(ConfigError, match=r"wall is no reward term; choose from sparse, dense"):
        compose(["reward.terms=[dense,wall]"])
    with pytest.raises(ConfigError, match=r"dense listed twice"):
        compose(["reward.terms=[dense,dense]"])


def test_a_terms_constants_are_set_whether_it_is_summed_or_not():
    cfg = compose(["reward=dense", "reward.sparse.bonus=10"])
    assert cfg.reward.terms == ["dense", "safe"] and cfg.reward.sparse.bonus == 10.0
    cfg = compose(["reward.terms=[path_following]", "reward.path_following.goal=3"])
    assert [type(t).__name__ for t in cfg.reward.chosen()] == ["PathFollowingTerm"]
    assert cfg.reward.chosen()[0].goal == 3.0


# a DSAC-AE run of fig1 from images (obs.frames=2, so 3 channels) saved with the pixel
# networks' channels as `algo.encoder_channels=[2,16,32,32]` and `decoder_channels=[32,32,16,2]`,
# whose observation ends were replaced by the observation's channels when the networks were built
OLD_IMAGE_RUN = (
    Path(__file__).resolve().parents[1]
    / "docs/results/fig1_image_bf16/runs/dsac_ae-focal-shaped-fig1-image-seed0"
)


def test_an_old_image_run_reloads_its_networks_channels_without_the_observations_ends(tmp_path):
    from vasctk.algos import make_agent
    from vasctk.algos.base import resolve_device

    saved = (OLD_IMAGE_RUN / "config.yaml").read_text()
    assert "encoder_channels" in saved and "decoder_channels" in saved  # the old keys
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    shutil.copy(OLD_IMAGE_RUN / ".hydra" / "overrides.yaml", run / ".hydra" / "overrides.yaml")
    shutil.copy(OLD_IMAGE_RUN / "config.yaml", run / "config.yaml")
    cfg = load_run_config(run)
    assert cfg.algo.conv_channels == [16, 32, 32] and cfg.algo.deconv_channels == [32, 32, 16]
    # the networks the run trained: 3 channels in (vessel + 2 wire frames), 3 reconstructed
    agent = make_agent(cfg.algo, (3, 64, 64), 10, resolve_device("cpu"))
    convs = [m for m in agent.encoder.modules() if isinstance(m, torch.nn.Conv2d)]
    assert [(c.in_channels, c.out_channels) for c in convs] == [(3, 16), (16, 32), (32, 32)]
    deconvs = [m for m in agent.decoder.modules() if isinstance(m, torch.nn.ConvTranspose2d)]
    assert deconvs[-1].out_channels == 3


def test_old_channel_overrides_become_todays_keys():
    from vasctk.config.migrate import migrate_overrides

    out, _ = migrate_overrides(
        ["algo.encoder_channels=[2,16,32,32]", "+algo.decoder_channels=[32, 32, 16, 2]", "seed=1"]
    )
    assert out == ["algo.conv_channels=[16,32,32]", "+algo.deconv_channels=[32,32,16]", "seed=1"]
    assert compose([o.lstrip("+") for o in out[:2]]).algo.conv_channels == [16, 32, 32]
