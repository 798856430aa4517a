"""The chained-link wire in real PyBullet, through the env (tip tracked on the phantom)."""

import numpy as np
import pytest

from vasctk.config.compose import compose
from vasctk.env.core import make_env
from vasctk.phantoms.tree import Branch, VesselTree
from vasctk.physics.backend import RobotCommand, StartState
from vasctk.physics.pybullet_backend import PyBulletBackend

FORWARD, BACKWARD, CCW_FAST = 0, 5, 2


@pytest.fixture(scope="module")
def env():
    e = make_env(compose(["obs=state", "env.max_steps=5000"]))
    yield e
    e.close()


def test_advancing_moves_tip_along_the_vessel(env):
    env.reset(seed=0)
    s0 = env._info.path_s
    for _ in range(15):
        res = env.step(FORWARD)
    assert res.info["in_model"] == 1.0
    assert env._info.path_s - s0 > 15.0  # 2 mm per action commanded


def test_retracting_pulls_tip_back(env):
    env.reset(seed=1)
    for _ in range(10):
        env.step(FORWARD)
    s_in = env._info.path_s
    for _ in range(5):
        env.step(BACKWARD)
    assert s_in - env._info.path_s > 5.0


def test_rotating_turns_the_tip_heading(env):
    env.reset(seed=2)
    for _ in range(8):
        env.step(FORWARD)
    headings = []
    for _ in range(8):  # rotate in place: forward/backward alternate, fast CCW
        env.step(CCW_FAST)
        env.step(CCW_FAST + 5)
        d = env.telemetry.tip_direction
        headings.append(np.degrees(np.arctan2(d[1], d[0])))
    assert np.ptp(headings) > 20.0


def test_tip_never_leaves_the_lumen_through_a_wall(env):
    rng = np.random.default_rng(0)
    env.reset(seed=3)
    tracker = env.tracker
    for _ in range(2000):
        res = env.step(int(rng.integers(10)))
        tip = env.telemetry.tip
        # out of the model only through an open end: outside the plate (an open vessel end
        # or back out through the outset), never through a wall inside it
        assert tracker.in_lumen(tip) or not tracker.inside_plate(tip), tip
        if res.terminated or res.truncated:
            env.reset(seed=int(rng.integers(1000)))


def test_same_seed_same_trajectory():
    cfg = compose(["obs=state"])
    tips = []
    for _ in range(2):
        e = make_env(cfg)
        e.reset(seed=7)
        rng = np.random.default_rng(7)
        tips.append(
            np.array([e.step(int(rng.integers(10))) and e.telemetry.tip for _ in range(30)])
        )
        e.close()
    np.testing.assert_array_equal(tips[0], tips[1])


def test_force_is_measured_and_grows_against_a_closed_end():
    # a straight vessel that ends closed 40 mm past the outset
    tree = VesselTree.from_branches(
        "dead_end",
        [Branch(np.array([[50.0, 0.0], [50.0, 40.0]]), 2.0, None)],
        targets_mm=[(50.0, 35.0)],
        plate_size=(100.0, 100.0),
    )
    backend = PyBulletBackend(tree)
    backend.reset(StartState(insertion=5.0, rotation=0.0))
    free = [backend.step(RobotCommand(4.0, 0.0), 0.5).force for _ in range(5)]
    for _ in range(25):  # the tip reaches the end wall after ~17 actions
        tel = backend.step(RobotCommand(4.0, 0.0), 0.5)
    backend.close()
    assert tel.tip[1] < 42.0  # held by the end wall (end cap: 40 mm + 2 mm radius)
    assert tel.force > 5 * max(free)


@pytest.mark.parametrize("name", ["fig1", "fig8", "straight", "proc3", "proc101", "proc204"])
def test_wire_reaches_every_target_of_the_phantom(name):
    from vasctk.phantoms import load

    cfg = compose([f"phantom={name}" if not name.startswith("proc") else f"phantom.name={name}"])
    tree = load(cfg.phantom)
    backend = PyBulletBackend(tree)
    longest = max(tree.correct_path(i).length for i in range(len(tree.targets)))
    # the insertion joint's travel (wire length less 5 mm of the robot's grip) covers the
    # longest correct path, outset to target
    assert backend.wire_length - 5.0 >= longest
    backend.close()
