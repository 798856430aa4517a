"""The wire in real MuJoCo (``backend=mujoco``): the backend contract PyBullet's tests hold
it to, and the fidelity it was built for (side branches, Y forks, walls that hold)."""

import numpy as np
import pytest

from vasctk.bench.reach import _fork
from vasctk.config.compose import compose
from vasctk.env.backends import make_backend
from vasctk.env.make import assemble, make_env
from vasctk.evaluation.episodes import run_episode
from vasctk.evaluation.expert import ExpertPolicy
from vasctk.phantoms.drawn import DRAWN_PLATES
from vasctk.phantoms.mask import from_mask, sharp_corner_mask
from vasctk.phantoms.tree import Branch, VesselTree
from vasctk.physics.backend import RobotCommand, StartState
from vasctk.physics.mujoco_backend import MujocoBackend

MUJOCO = "backend=mujoco"


def _dead_end() -> VesselTree:
    """A straight vessel 6 mm wide that ends closed 40 mm past the outset (the target in its
    end cap, so the wire is long enough to reach the end)."""
    return VesselTree.from_branches(
        "dead_end",
        [Branch(np.array([[50.0, 0.0], [50.0, 40.0]]), 3.0, None)],
        targets_mm=[(50.0, 41.5)],
        plate_size=(100.0, 100.0),
    )


def test_the_mujoco_backend_is_composed_by_its_config_group():
    cfg = compose([MUJOCO])
    assert cfg.backend.name == "mujoco"
    assert cfg.backend.simulated_wire() is cfg.backend.wire
    with pytest.raises(ValueError, match=r"backend.wire.tip_shape='hook'.*angled or arc"):
        compose([MUJOCO, "backend.wire.tip_shape=hook"])  # refused while composing
    wire = cfg.backend.wire
    wire.tip_shape = "hook"  # a wire built in code: the backend checks it
    with pytest.raises(ValueError, match=r"backend.wire.tip_shape='hook'.*angled or arc"):
        MujocoBackend(_dead_end(), wire)


def test_telemetry_has_the_shapes_and_units_of_the_backend_contract():
    backend = MujocoBackend(_dead_end())
    tel = backend.reset(StartState(insertion=20.0, rotation=0.3))
    n = len(tel.wire_points)
    assert tel.wire_points.shape == (n, 2) and n == backend.n_shaft + backend.params.tip_links + 2
    np.testing.assert_allclose(tel.tip, tel.wire_points[-1])
    assert np.linalg.norm(tel.tip_direction) == pytest.approx(1.0)
    assert tel.bend_angles.shape == (n - 2,) and np.all(tel.bend_angles >= 0.0)
    # the tip lies `insertion` mm past the outset (50, 0), up the vessel
    assert tel.insertion == pytest.approx(20.0, abs=0.1)
    assert 16.0 < tel.tip[1] < 21.0 and abs(tel.tip[0] - 50.0) < 3.0  # the bent tip: aside
    assert tel.rotation == 0.3 and tel.time == 0.0 and tel.force == 0.0
    # from rest the wire lags the robot's speed for about 1 s (1.4-1.7 mm a step at the
    # 2 mN stall), then follows it
    for _ in range(2):
        first = backend.step(RobotCommand(4.0, 0.0), 0.5)
    moved = backend.step(RobotCommand(4.0, 0.0), 0.5)
    assert moved.time == 1.5 and moved.insertion - first.insertion == pytest.approx(2.0, abs=0.2)
    assert moved.tip[1] > first.tip[1] + 1.0
    assert 0.0 < moved.force <= 2e-3  # newtons, at most the robot's stall (2 mN)
    assert not moved.diverged
    backend.close()


def test_force_grows_against_a_closed_end_and_the_wall_holds_the_tip():
    backend = MujocoBackend(_dead_end())
    # from 20 mm: the first ~12 mm past the outset the tip's bend and the distal shaft are
    # squeezed where the introducer opens into the vessel, and the robot reads up to 2 mN
    backend.reset(StartState(insertion=20.0, rotation=0.0))
    free = [backend.step(RobotCommand(4.0, 0.0), 0.5).force for _ in range(5)]
    for _ in range(20):  # the tip reaches the end wall after ~10 actions
        tel = backend.step(RobotCommand(4.0, 0.0), 0.5)
    assert tel.tip[1] < 43.3  # end cap: 40 mm + 3 mm radius
    # stalled at the robot's limit, several times the push along the free vessel
    assert tel.force > 0.75 * backend.params.robot_gain * 4.0 * 1e-6  # the stall at 4 mm/s
    assert tel.force > 3 * np.median(free)
    assert _dead_end().beyond_the_lumen(tel.wire_points) < 0.2


def test_the_unsafe_force_is_the_backends_calibration_unless_the_config_sets_one():
    def threshold(*overrides):
        env = make_env(compose(["phantom=straight", "obs=state", *overrides]))
        env.close()
        return env.termination.force_threshold

    # between what the expert reads deep in fig1 (<= 1.0 mN) and the stall (4 mN)
    assert threshold(MUJOCO) == 2e-3
    assert threshold() == 7e-4  # PyBullet's
    assert threshold(MUJOCO, "env.force_threshold=1e-3") == 1e-3


def test_a_seeded_episode_is_the_same_on_a_fresh_backend_and_after_another_episode():
    cfg = compose([MUJOCO, "obs=state", "phantom=fork"])

    def tips(env, seed: int) -> np.ndarray:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        return np.array([env.step(int(rng.integers(10))) and env.telemetry.tip for _ in range(25)])

    fresh = make_env(cfg)
    first = tips(fresh, 3)
    reused = make_env(cfg)
    tips(reused, 7)
    np.testing.assert_array_equal(first, tips(reused, 3))
    assert not np.array_equal(first, tips(reused, 4))


def test_a_step_that_blows_up_is_reported_and_truncates_the_episode_without_reward():
    env = make_env(compose([MUJOCO, "obs=state", "phantom=fork", "backend.wire.max_refinements=0"]))
    env.reset(seed=0)
    before = env.telemetry.wire_points.copy()
    env.backend.data.qvel[:] = 1e12  # what a solver blow-up leaves behind
    res = env.step(0)
    assert "diverged" in res.info
    assert res.truncated and not res.terminated and res.reward == 0.0
    # the wire is reported where the step started, not where the blow-up flung it
    np.testing.assert_allclose(env.telemetry.wire_points, before, atol=1e-6)


@pytest.mark.parametrize("angle", [30, 45, 60, 90])
def test_the_expert_enters_a_side_branch_off_a_vessel_that_goes_on(angle):
    """Measured: 3 of 3 seeds at every angle (the bench's `reach` section runs more)."""
    tree = _fork(0, angle, +1, trunk_goes_on=True)
    cfg = compose([MUJOCO, "obs=state", "env.max_steps=150"])
    env = assemble(tree, make_backend(cfg.backend, tree), cfg)
    assert run_episode(env, ExpertPolicy(max_aim_deg=40.0), seed=0).success


@pytest.mark.parametrize("side", [-1, 1])
def test_the_expert_enters_either_daughter_of_a_y_fork(side):
    tree = _fork(30, 30, side, trunk_goes_on=False)
    cfg = compose([MUJOCO, "obs=state", "env.max_steps=150"])
    env = assemble(tree, make_backend(cfg.backend, tree), cfg)
    assert run_episode(env, ExpertPolicy(max_aim_deg=40.0), seed=1).success


def test_random_pushes_into_sharp_corners_stay_near_the_lumen():
    """A sharp-cornered mask the bench does not use (it takes 0-2). Measured over these 300
    random actions: no wire point beyond the lumen and no blow-up (masks 4 and 5 too)."""
    img, outset, target = sharp_corner_mask(3)
    tree = from_mask(img, outset, [target])
    cfg = compose([MUJOCO, "obs=state", "env.max_steps=300"])
    env = assemble(tree, make_backend(cfg.backend, tree), cfg)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    worst, blow_ups = 0.0, 0
    for _ in range(300):
        res = env.step(int(rng.integers(10)))
        blow_ups += "diverged" in res.info
        worst = max(worst, tree.beyond_the_lumen(env.telemetry.wire_points))
        if res.terminated or res.truncated:
            env.reset()
    assert worst <= 0.2 and blow_ups == 0, (worst, blow_ups)


@pytest.mark.parametrize(
    "plate", ["siphon, 5 mm bends", "hairpin, 8 mm", "tortuous, 5.4 mm bends", "arch, branch 2"]
)
def test_the_expert_gets_through_plates_drawn_as_masks(plate):
    """Measured (make bench, reach): 8 of 8 episodes on each of the drawn plates; PyBullet's
    angled wire none of the siphon's, its default wire none of the arch's third branch."""
    img, outset, target = DRAWN_PLATES[plate]()
    tree = from_mask(img, outset, [target])
    cfg = compose([MUJOCO, "obs=state", "env.max_steps=500"])
    env = assemble(tree, make_backend(cfg.backend, tree), cfg)
    assert run_episode(env, ExpertPolicy(), seed=0).success


@pytest.mark.parametrize("name", ["proc3", "proc101"])
def test_the_expert_reaches_the_targets_of_generated_anatomies(name):
    env = make_env(compose([MUJOCO, "obs=state", "phantom=straight", f"phantom.name={name}",
                            "env.max_steps=400"]))  # fmt: skip
    assert run_episode(env, ExpertPolicy(), seed=0).success


def test_many_mujoco_envs_step_at_once_in_worker_processes():
    """Gymnasium's asynchronous vector env over the registered id: one simulation per
    process (make bench's env section times 1 against 2 workers)."""
    import gymnasium as gym

    envs = gym.make_vec("vasctk/GuidewireNav-v0", num_envs=2, vectorization_mode="async",
                        backend="mujoco", obs="state", phantom="fork")  # fmt: skip
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs.shape[0] == 2 and not np.array_equal(obs[0], obs[1])
        for _ in range(5):
            obs, reward, _, _, info = envs.step(np.array([0, 0]))
        assert obs.shape[0] == 2 and np.all(np.isfinite(obs)) and reward.shape == (2,)
        assert np.all(info["tip_y"] > 10.0)  # both wires went up the vessel
    finally:
        envs.close()
