import numpy as np
import pytest

from vasctk.config.backends import BackendOptions
from vasctk.config.rewards import (
    DenseTerm,
    PathFollowingTerm,
    RewardConfig,
    SafeTerm,
    SparseTerm,
)
from vasctk.env.rewards import make_reward, make_term
from vasctk.phantoms.tracking import StepInfo

THRESHOLD = BackendOptions().unsafe_force()  # PyBullet's


def info(
    d_px=100.0,
    on_path=True,
    in_model=True,
    reached=False,
    force=0.0,
    path_s=0.0,
    deviation=0.0,
    bend=0.0,
    euclid=50.0,
    alignment=1.0,
    radius=2.0,
) -> StepInfo:
    return StepInfo(
        tip=np.zeros(2),
        on_path=on_path,
        in_model=in_model,
        reached_target=reached,
        distance_to_target=d_px * 150 / 140,
        distance_to_target_px=d_px,
        target_distance_euclid=euclid,
        path_s=path_s,
        progress=0.0,
        deviation=deviation,
        path_index=0,
        force=force,
        bend_energy=bend,
        heading_alignment=alignment,
        lumen_radius=radius,
    )


def test_sparse():
    term = make_term(SparseTerm(), THRESHOLD)
    assert term(info(), info(reached=True)) == 400.0
    assert term(info(), info()) == 0.0


def test_dense_cases():
    r = make_term(DenseTerm(), THRESHOLD)
    assert r(info(100.0), info(97.5)) == pytest.approx(2.5)  # approach on the path
    assert r(info(97.5), info(100.0)) == pytest.approx(-2.5)  # retreat on the path
    assert r(info(), info(on_path=False)) == -20.0  # enters a wrong branch
    assert r(info(on_path=False), info(on_path=False)) == 0.0  # stays in it
    assert r(info(on_path=False), info()) == 20.0  # back to the correct path
    assert r(info(), info(on_path=False, in_model=False)) == -50.0  # leaves the model


def test_safe():
    s = make_term(SafeTerm(), 0.5)
    assert s(info(), info(force=0.6)) == -200.0
    assert s(info(), info(force=0.4)) == 0.0


def test_presets_sum_their_terms():
    prev, cur = info(100.0), info(90.0, reached=True, force=1.0)
    full, parts = make_reward(RewardConfig(), THRESHOLD)(prev, cur)
    assert parts == {"sparse": 400.0, "dense": pytest.approx(10.0), "safe": -200.0}
    assert full == pytest.approx(210.0)
    dense, _ = make_reward(RewardConfig(terms=["dense", "safe"]), THRESHOLD)(prev, cur)
    sparse, _ = make_reward(RewardConfig(terms=["sparse", "safe"]), THRESHOLD)(prev, cur)
    assert dense == pytest.approx(-190.0) and sparse == pytest.approx(200.0)


def test_path_following_algorithm3():
    r = make_term(PathFollowingTerm(), THRESHOLD)
    # 3 mm progress, aligned (alignment 1 -> factor 1.5), small deviation, no bend, no goal
    v = r(info(path_s=0.0), info(path_s=3.0, deviation=1.0, alignment=1.0, radius=2.0))
    assert v == pytest.approx(0.1 * (10 * 0.3 * 1.5 - 0.5))
    # deviation 4 mm beyond a 2 mm radius is penalised, bend energy too, goal within 0.5 cm
    v = r(info(), info(deviation=4.0, bend=2.0, euclid=3.0, alignment=-1.0, radius=2.0))
    assert v == pytest.approx(0.1 * (50 - 0.7 * 0.4 - 0.005 * 2.0 - 0.5))


def test_end_on_unsafe_terminates_at_the_force_threshold():
    from vasctk.config.compose import compose
    from vasctk.env.make import make_env

    base = ["phantom=straight", "env.force_threshold=1e-9"]  # any force is over it
    env = make_env(compose([*base, "env.end_on_unsafe=true"]))
    env.reset(seed=0)
    res = env.step(0)
    assert res.terminated and res.info["reward_safe"] == -200.0
    env = make_env(compose(base))  # the paper's rule: penalise, go on
    env.reset(seed=0)
    res = env.step(0)
    assert not res.terminated and res.info["reward_safe"] == -200.0


class ForcePenalty:
    """A user's term, loaded by import path (reward.extra_terms)."""

    name = "force_penalty"

    def __call__(self, prev: StepInfo, cur: StepInfo) -> float:
        return -1e3 * cur.force


def test_extra_terms_are_loaded_by_import_path_and_summed():
    prev, cur = info(100.0), info(90.0, force=2e-4)
    cfg = RewardConfig(terms=["dense"], extra_terms=[f"{__name__}:ForcePenalty"])
    total, parts = make_reward(cfg, THRESHOLD)(prev, cur)
    assert parts == {"dense": pytest.approx(10.0), "force_penalty": pytest.approx(-0.2)}
    assert total == pytest.approx(9.8)


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("ForcePenalty", "is not module:Class"),
        ("no_such_module_here:X", "cannot import 'no_such_module_here'"),
        (f"{__name__}:Missing", "has no 'Missing'"),
        (f"{__name__}:info", "needs a `name`"),
    ],
)
def test_a_bad_extra_term_names_the_key_and_the_fix(path, message):
    with pytest.raises(ValueError, match=message) as err:
        make_reward(RewardConfig(extra_terms=[path]), THRESHOLD)
    assert "reward.extra_terms" in str(err.value)
