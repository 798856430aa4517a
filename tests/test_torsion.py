"""Torque transmission along the wire (backend.wire.torsion=elastic, physics/torsion.py)."""

import numpy as np
import pytest

from vasctk.bench.torsion import roll_curve, straight_vessel, wavy_vessel
from vasctk.config.compose import compose
from vasctk.physics.pybullet_backend import PyBulletBackend
from vasctk.physics.torsion import TorsionChain


def test_a_free_shaft_turns_the_tip_with_the_robot():
    chain = TorsionChain(np.full(40, 50.0))
    chain.reset(0.0)
    assert chain.step(0.7, np.zeros(40)) == pytest.approx(0.7)


def test_a_pinned_tip_turns_once_the_twist_beats_its_friction_and_lags_by_friction_over_stiffness():
    # 40 springs of 50 in series: 1.25 per rad; the tip held by a friction torque of 0.5
    chain = TorsionChain(np.full(40, 50.0), kinetic_ratio=1.0)
    chain.reset(0.0)
    friction = np.zeros(40)
    friction[-1] = 0.5
    assert chain.step(0.3, friction) == pytest.approx(0.0)  # 0.3 · 1.25 < 0.5: stuck
    assert chain.step(1.0, friction) == pytest.approx(1.0 - 0.5 / 1.25)
    assert chain.phi[0] == pytest.approx(1.0 - 0.5 / 50)  # the shaft holds the twist
    # turning back, the stored twist unwinds before the tip moves the other way
    assert chain.step(0.9, friction) == pytest.approx(0.6)


def test_stuck_links_that_break_free_whip_the_tip_round():
    # friction along the whole shaft, sliding friction below sticking friction
    chain = TorsionChain(np.full(40, 50.0), kinetic_ratio=0.5)
    chain.reset(0.0)
    friction = np.full(40, 0.02)
    drive = np.radians(np.arange(0, 721, 5.0))
    tip = np.array([chain.step(d, friction) for d in drive])
    jumps = np.diff(tip)
    assert jumps.max() > 1.5 * np.radians(5.0)  # a whip: the tip outruns the robot
    assert np.all(tip <= drive + 1e-9)  # but never leads it
    assert drive[-1] - tip[-1] < np.radians(90)  # and it keeps up on average


def test_tip_roll_follows_the_robot_in_a_straight_vessel_and_lags_in_a_curved_one():
    commanded, tip = roll_curve(straight_vessel(), "elastic", push_steps=20)
    lag = commanded - tip
    assert np.median(lag) < 3.0 and lag.max() < 10.0, lag  # only the bent tip rubs
    commanded, tip = roll_curve(wavy_vessel(), "elastic", push_steps=70)  # pushed to the end
    lag = commanded - tip
    assert np.median(lag) > 15.0, lag
    assert tip[-1] > 180.0  # it still turns
    # torsion=rigid is the 1:1 model of earlier versions, in the same bends
    commanded, tip = roll_curve(wavy_vessel(), "rigid", push_steps=70)
    np.testing.assert_allclose(tip, commanded, atol=1e-6)


def test_an_unknown_torsion_model_is_refused_naming_the_key():
    wire = compose(["phantom=straight"]).backend.wire
    wire.torsion = "springy"
    tree = wavy_vessel()
    with pytest.raises(ValueError, match=r"backend\.wire\.torsion='springy'"):
        PyBulletBackend(tree, wire)
