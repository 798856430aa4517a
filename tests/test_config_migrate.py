"""Runs saved under the old flat reward keys still load, with the same reward as then."""

import shutil
from pathlib import Path

import pytest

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
