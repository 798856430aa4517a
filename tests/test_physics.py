"""The chained-link wire in real PyBullet, through the env (tip tracked on the phantom)."""

from collections.abc import Callable

import numpy as np
import pytest

from vasctk.config.compose import compose
from vasctk.env.core import GuidewireEnv
from vasctk.env.make import assemble, make_env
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


@pytest.mark.parametrize("phantom", ["fig1", "fig8"])
def test_tip_never_leaves_the_lumen_through_a_wall(phantom):
    env = make_env(compose([f"phantom={phantom}", "obs=state", "env.max_steps=300"]))
    rng = np.random.default_rng(0)
    env.reset(seed=3)
    tracker, blow_ups = env.tracker, 0
    for _ in range(2000):
        res = env.step(int(rng.integers(10)))
        tip = env.telemetry.tip
        if "diverged" in res.info:
            # a rare solver blow-up (about 1 in 5,000 random actions in fig8's bends) is
            # caught and ends the episode; the flung tip is not a wall crossing
            blow_ups += 1
            assert res.truncated and not res.terminated
        else:
            # out of the model only through an open end: outside the plate (an open vessel
            # end or back out through the outset), never through a wall inside it
            assert tracker.in_lumen(tip) or not tracker.inside_plate(tip), tip
        if res.terminated or res.truncated:
            env.reset(seed=int(rng.integers(1000)))
    env.close()
    assert blow_ups <= 1


def _random_tips(overrides: list[str], steps: int) -> tuple[np.ndarray, int]:
    """Tip positions over seeded random actions on the default phantom, and the steps the
    backend reran finer."""
    e = make_env(compose(["obs=state", *overrides]))
    e.reset(seed=7)
    rng = np.random.default_rng(7)
    tips = []
    for _ in range(steps):
        e.step(int(rng.integers(10)))
        tips.append(e.telemetry.tip)
    refined = e.backend.refined_steps
    e.close()
    return np.array(tips), refined


def test_same_seed_same_trajectory():
    (first, _), (second, _) = _random_tips([], 30), _random_tips([], 30)
    np.testing.assert_array_equal(first, second)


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


def _expert_successes(overrides: list[str], seeds: range, max_steps: int = 400) -> int:
    from vasctk.evaluation.episodes import run_episode
    from vasctk.evaluation.expert import ExpertPolicy

    cfg = compose(["obs=state", f"env.max_steps={max_steps}", *overrides])
    env = make_env(cfg)
    expert = ExpertPolicy()
    wins = sum(run_episode(env, expert, s).success for s in seeds)
    env.close()
    return wins


@pytest.mark.parametrize(("phantom", "seeds", "needed"), [("fig1", 3, 2), ("fig8", 2, 1)])
def test_steering_by_rotation_reaches_the_target_of_each_builtin_phantom(phantom, seeds, needed):
    # the scripted expert only translates and rotates at the proximal end, like the robot:
    # reaching the target means the bent tip can be turned into every branch on the path
    assert _expert_successes([f"phantom={phantom}"], range(seeds)) >= needed


def test_a_floppy_distal_shaft_follows_the_tip_into_the_daughter_it_points_at():
    # fig1, starts on which a uniformly stiff shaft went straight into the wrong daughter at
    # the first fork however the tip pointed (the expert looped there for 400 steps): with
    # the graded wire (backend.wire.distal_length) the shaft bends after the tip. Measured
    # with 2026-12-16's walls, seeds 10000-10019: stiff 11 of 20, graded 20 of 20
    seeds = [10000, 10017]
    stiff = _expert_successes(["phantom=fig1", "backend.wire.distal_length=0"], seeds)
    graded = _expert_successes(["phantom=fig1"], seeds)
    assert stiff == 0 and graded == len(seeds), (stiff, graded)


@pytest.fixture
def y_fork(monkeypatch):
    """A straight vessel ending in a symmetric Y; the fork's daughters leave at ±35°."""
    from vasctk.phantoms import builtin

    def make(side: float) -> VesselTree:
        fork = np.array([75.0, 60.0])
        branches = [Branch(np.array([[75.0, 0.0], fork]), 2.2, None)]
        for s in (-1.0, 1.0):
            a = np.radians(35.0) * s
            d = np.array([np.sin(a), np.cos(a)])
            branches.append(Branch(np.array([fork, fork + 50 * d]), 1.9, 0))
        a = np.radians(35.0) * side
        target = fork + 40 * np.array([np.sin(a), np.cos(a)])
        return VesselTree.from_branches("y_fork", branches, targets_mm=[tuple(target)])

    for name, side in (("y_left", -1.0), ("y_right", 1.0)):
        monkeypatch.setitem(builtin.BUILTIN, name, lambda side=side: make(side))


@pytest.mark.parametrize("daughter", ["y_left", "y_right"])
def test_rotation_steers_the_tip_into_either_daughter_of_a_fork(y_fork, daughter):
    assert _expert_successes(["phantom=straight", f"phantom.name={daughter}"], range(2), 150) >= 1


def test_a_simulator_blow_up_truncates_the_episode_without_reward():
    # 6 substeps (83 ms) is too coarse for a jammed wire in fig8's bends: it blows up, and
    # with no reruns at finer substeps the episode ends there
    env = make_env(compose(["phantom=fig8", "obs=state", "backend.wire.substeps=6",
                            "backend.wire.max_refinements=0"]))  # fmt: skip
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(3000):
        res = env.step(int(rng.choice([FORWARD, BACKWARD])))
        if "diverged" in res.info:
            break
        if res.terminated or res.truncated:
            env.reset()
    env.close()
    assert "diverged" in res.info, "no blow-up provoked: the guard is untested"
    assert res.truncated and not res.terminated and res.reward == 0.0


def _distance_to_outline(outline: list[np.ndarray], xy: np.ndarray) -> float:
    best = np.inf
    for poly in outline:
        a, b = poly, np.roll(poly, -1, axis=0)
        ab = b - a
        t = np.clip(np.sum((xy - a) * ab, axis=1) / (np.sum(ab**2, axis=1) + 1e-12), 0.0, 1.0)
        best = min(best, float(np.min(np.linalg.norm(a + t[:, None] * ab - xy, axis=1))))
    return best


def _in_convex(piece: np.ndarray, xy: np.ndarray) -> bool:
    from scipy.spatial import Delaunay

    return bool(Delaunay(piece).find_simplex(xy) >= 0)


def _walls_of(source: str) -> tuple[VesselTree, list[np.ndarray], Callable, list[np.ndarray]]:
    """The phantom (a built-in, or sharp<seed>: a sharp-cornered mask), its wall outline,
    the outline's inside(xy) look-up and its 2.5 mm wall pieces."""
    from vasctk.phantoms import load
    from vasctk.phantoms.mask import from_mask, sharp_corner_mask
    from vasctk.physics.walls import wall_outline, wall_slabs

    if source.startswith("sharp"):
        img, outset, target = sharp_corner_mask(int(source[-1]))
        tree = from_mask(img, outset, [target])
    else:
        tree = load(compose([f"phantom={source}"]).phantom)
    outline, inside = wall_outline(tree, 50.0, 0.75)
    return tree, outline, inside, wall_slabs(outline, inside, 2.5)


@pytest.mark.parametrize("source", ["fig1", "fig8", "sharp0", "sharp2"])
def test_thick_wall_slabs_stay_out_of_every_lumen_and_close_every_corner(source):
    tree, outline, inside, pieces = _walls_of(source)
    assert len(pieces) >= sum(len(p) for p in outline)
    rng = np.random.default_rng(0)
    for piece in pieces:
        # points well inside each convex piece: wall, never the lumen of this vessel or of
        # one close behind it (between a fork's daughters the wall is thinner than 2.5 mm)
        for w in rng.dirichlet(np.ones(len(piece)), size=8):
            xy = w @ piece
            if _distance_to_outline(outline, xy) > 0.4:
                assert not inside(xy), (piece, xy)
    # behind every outline vertex on the plate, including the sharp convex corners, there is
    # solid wall (off the plate, the introducer and open-end extensions meet at odd angles)
    w, h = tree.plate_size
    for poly in outline:
        for k in range(len(poly)):
            if not (1.0 < poly[k][0] < w - 1.0 and 1.0 < poly[k][1] < h - 1.0):
                continue
            outward = []
            for u in (poly[k] - poly[k - 1], poly[(k + 1) % len(poly)] - poly[k]):
                n = np.array([-u[1], u[0]]) / (np.linalg.norm(u) + 1e-12)
                outward.append(n if not inside(poly[k] + 0.3 * n) else -n)
            m = outward[0] + outward[1]
            if np.linalg.norm(m) < 1e-6:
                continue
            probe = poly[k] + 0.25 * m / np.linalg.norm(m)  # within the thinnest slab
            if not inside(probe):
                assert any(_in_convex(pc, probe) for pc in pieces), (poly[k], probe)


@pytest.mark.parametrize("source", ["fig1", "sharp0", "sharp2"])
def test_the_solid_just_behind_every_wall_is_filled_by_slabs(source):
    """A link pushed through a thin slab into hollow solid ran free there (16 mm beyond the
    lumen on sharp0). Points of solid 0.3-1.2 mm behind the outline lie inside a slab or a
    wedge's core: measured 99.6-100 % on fig1, fig8 and the three sharp masks (86-95 %
    before slabs were cut where the solid behind them thins and wedges got cores)."""
    from matplotlib.path import Path

    tree, outline, inside, pieces = _walls_of(source)
    w, h = tree.plate_size
    pts = np.random.default_rng(0).uniform([2, 2], [w - 2, h - 2], size=(30000, 2))
    pts = pts[[not inside(p) for p in pts]]
    depth = np.array([_distance_to_outline(outline, p) for p in pts])
    pts = pts[(depth > 0.3) & (depth < 1.2)]
    covered = np.zeros(len(pts), bool)
    for piece in pieces:
        covered |= Path(piece).contains_points(pts)
    assert len(pts) > 300 and covered.mean() > 0.99, (len(pts), covered.mean())


def _blow_ups_in_fig8(*overrides: str, actions: int = 400) -> tuple[int, int]:
    """Blow-ups and steps rerun finer over random actions in fig8's bends."""
    env = make_env(compose(["phantom=fig8", "obs=state", *overrides]))
    rng, blow_ups = np.random.default_rng(0), 0
    env.reset(seed=0)
    for i in range(actions):
        res = env.step(int(rng.integers(10)))
        blow_ups += "diverged" in res.info
        if res.terminated or res.truncated:
            env.reset(seed=100 + i)
    refined = env.backend.refined_steps
    env.close()
    return blow_ups, refined


def test_a_step_that_blows_up_is_rerun_from_its_start_at_finer_substeps():
    # 4 substeps (125 ms) is far too coarse for fig8's bends with the uniform 4 mm shaft.
    # Measured over these 400 actions: 31 blow-ups without reruns; 5 with up to two reruns
    # (8, then 16 substeps). The graded default shaft blew up 0 times here (11 at 3 substeps
    # against the uniform shaft's 35), so it cannot provoke them (docs/physics.md).
    uniform, coarse_step = "backend/wire=uniform", "backend.wire.substeps=4"
    coarse, _ = _blow_ups_in_fig8(uniform, coarse_step, "backend.wire.max_refinements=0")
    rerun, refined = _blow_ups_in_fig8(uniform, coarse_step)
    assert coarse >= 10, "no blow-ups provoked: the reruns are untested"
    assert rerun <= coarse / 3 and refined > rerun, (coarse, rerun, refined)
    graded, _ = _blow_ups_in_fig8(coarse_step, "backend.wire.max_refinements=0")
    assert graded <= coarse / 3, (graded, coarse)


def test_reruns_change_nothing_where_nothing_blows_up():
    without, _ = _random_tips(["backend.wire.max_refinements=0"], 40)
    with_reruns, refined = _random_tips(["backend.wire.max_refinements=2"], 40)
    assert refined == 0
    np.testing.assert_array_equal(without, with_reruns)


def _sharp_corner_env(mask: int, overrides: tuple[str, ...]) -> tuple[VesselTree, GuidewireEnv]:
    """Sharp-cornered mask ``mask`` and an env on it, as ``make bench`` (section ``reach``)."""
    from vasctk.bench.reach import _on
    from vasctk.phantoms.mask import from_mask, sharp_corner_mask

    img, outset, target = sharp_corner_mask(mask)
    tree = from_mask(img, outset, [target])
    return tree, _on(tree, 400, overrides)


def _furthest_beyond_the_lumen(
    *overrides: str, actions: int = 300, mask: int = 1, expert: bool = False
) -> tuple[float, int]:
    """mm of the wire point furthest outside the lumen (the model's radius) over random
    actions (or the expert's) on a sharp-cornered mask, as ``make bench`` measures it
    (section ``reach``), and the steps in which the robot was held at a wall."""
    from vasctk.evaluation.expert import ExpertPolicy

    tree, env = _sharp_corner_env(mask, overrides)
    rng, worst = np.random.default_rng(mask), 0.0
    obs, _ = env.reset(seed=0)
    policy = ExpertPolicy()
    policy.bind(env)
    for _ in range(actions):
        res = env.step(policy(obs) if expert else int(rng.integers(10)))
        obs = res.observation
        if "diverged" not in res.info:
            worst = max(worst, tree.beyond_the_lumen(env.telemetry.wire_points))
        if res.terminated or res.truncated:
            obs, _ = env.reset(seed=int(rng.integers(1000)))
            policy.bind(env)
    held = env.backend.held_steps
    env.close()
    return worst, held


def test_random_pushes_into_sharp_corners_stay_near_the_lumen_and_stiffer_contacts_halve_it():
    """Bullet's contacts alone (no robot held at the walls), on the uniform 4 mm shaft:
    0.55 mm (Bullet's contact error reduction) and 0.02 mm (contact_erp=0.5) over 300 random
    actions; the rest of the way to the lumen is the contact's softness under the tip's bend
    motors (docs/physics.md, "Contact softness"). The graded default shaft: 0.64 mm, and 1.24
    with contact_erp=0.5 (2026-12-18): the stiffer contact is a knob for the uniform shaft."""
    bullet_alone = ("backend/wire=uniform", "backend.wire.wall_limit_mm=null")
    default, _ = _furthest_beyond_the_lumen(*bullet_alone)
    stiffer, _ = _furthest_beyond_the_lumen(*bullet_alone, "backend.wire.contact_erp=0.5")
    assert default < 1.0
    assert stiffer < 0.8 * default and stiffer < 0.35, (default, stiffer)


HELD = "backend.wire.wall_limit_mm=0.2"


@pytest.mark.parametrize("mask", [3, 5])
def test_a_robot_held_at_the_walls_keeps_random_pushes_in_sharp_corners_inside(mask):
    """Masks the bench does not use (it takes 0-2). Measured over these 300 random actions:
    0.08 and 0.19 mm beyond the lumen with the robot held at the walls (the limit is 0.2),
    0.79 and 0.32 mm with Bullet's contacts alone (docs/physics.md, "Walls that hold")."""
    held_at_walls, held = _furthest_beyond_the_lumen(HELD, mask=mask)
    assert held_at_walls <= 0.25, held_at_walls
    bullet_alone, _ = _furthest_beyond_the_lumen(mask=mask)
    assert held > 0 and bullet_alone > held_at_walls, (bullet_alone, held_at_walls, held)


def test_the_expert_pushing_into_sharp_corners_no_longer_drives_the_wire_through_a_wall():
    """Measured over these 400 expert actions on mask 3: 0.47 mm with the robot held at the
    walls (95 steps held), 4.32 mm with Bullet's contacts alone. What is left is the rolled
    tip loaded by its own bend between floor, ceiling and wall (docs/physics.md)."""
    held_at_walls, held = _furthest_beyond_the_lumen(HELD, mask=3, expert=True, actions=400)
    bullet_alone, _ = _furthest_beyond_the_lumen(mask=3, expert=True, actions=400)
    assert held > 0
    assert held_at_walls < 1.0 and held_at_walls < bullet_alone / 3, (held_at_walls, bullet_alone)


def test_a_step_into_a_wall_holds_the_robot_and_says_so():
    """With a limit of 0 mm every step that takes a wire point beyond the lumen holds the
    robot: it reports the push it met and advances far less than commanded."""
    _, env = _sharp_corner_env(1, ("backend.wire.wall_limit_mm=0",))
    env.reset(seed=0)
    advanced = []
    for _ in range(150):
        before = env.telemetry.insertion
        res = env.step(FORWARD)
        if res.info.get("wall_held"):
            advanced.append(env.telemetry.insertion - before)
        if res.terminated or res.truncated:
            break
    env.close()
    assert advanced, "the wire never met a wall: the hold is untested"
    # 2 mm commanded a step; a held step is rerun with the push held
    assert np.median(advanced) < 0.5, advanced


def test_the_expert_makes_the_same_moves_through_continuous_actions():
    # with a rotation bound that holds the discrete robot's fastest turn (30° an action),
    # the continuous expert replays the discrete one's moves exactly: the same episode
    from vasctk.evaluation.episodes import run_episode
    from vasctk.evaluation.expert import ExpertPolicy

    records = []
    for action in (["action=discrete"], ["action=continuous", "action.max_rotation=0.53"]):
        cfg = compose(["phantom=fork", "obs=state", "env.max_steps=200", *action])
        env = make_env(cfg)
        records.append(run_episode(env, ExpertPolicy(), 3))
        env.close()
    discrete, continuous = records
    assert discrete.success and continuous.success
    assert continuous.steps == discrete.steps
    assert continuous.tip_path_length == pytest.approx(discrete.tip_path_length, abs=1e-6)


def _headings_while_rolling(*overrides: str) -> np.ndarray:
    """The tip's in-plane heading (deg) over a full roll in 15° steps, in a straight vessel."""
    from vasctk.bench.torsion import straight_vessel
    from vasctk.config.compose import compose
    from vasctk.physics.backend import RobotCommand, StartState
    from vasctk.physics.pybullet_backend import PyBulletBackend

    backend = PyBulletBackend(straight_vessel(), compose(list(overrides)).backend.wire)
    backend.reset(StartState(insertion=20.0, rotation=0.0))
    headings = []
    for _ in range(25):
        tel = backend.step(RobotCommand(0.0, np.radians(30.0)), 0.5)
        headings.append(np.degrees(np.arctan2(tel.tip_direction[0], tel.tip_direction[1])))
    backend.close()
    return np.array(headings)


def test_a_planar_tip_turns_its_heading_smoothly_with_the_roll():
    """A 90° tip of 3 links: rolled in 3-D, the floor and ceiling flatten it one way or the
    other and the heading plateaus, then jumps (measured 38° for a 15° roll); in the plate's
    projection (tip_model=planar) it follows 90° cos(roll), both ways, up to ±80°."""
    tip = ["backend.wire.tip_angle_deg=90", "backend.wire.tip_links=3"]
    rolled = _headings_while_rolling(*tip)
    planar = _headings_while_rolling(*tip, "backend.wire.tip_model=planar")
    assert np.abs(np.diff(planar)).max() < 30.0 < np.abs(np.diff(rolled)).max()
    assert planar.max() > 70.0 and planar.min() < -70.0


def _pushed_into_side_branch(wire: list[str], start_mm: float) -> float:
    """Closest approach (mm) to a target 40 mm into a 45° side branch (the vessel goes on
    past it) when the wire is only pushed, its bend turned towards the branch."""
    from vasctk.bench.reach import _fork

    tree = _fork(0, 45, +1, trunk_goes_on=True)
    target = tree.nodes[tree.targets[0]]
    backend = PyBulletBackend(tree, compose(wire).backend.wire)
    backend.reset(StartState(insertion=start_mm, rotation=np.pi))
    closest = np.inf
    for _ in range(45):
        tel = backend.step(RobotCommand(4.0, 0.0), 0.5)
        closest = min(closest, float(np.linalg.norm(tel.tip - target)))
    backend.close()
    return closest


@pytest.mark.parametrize("start_mm", [44.0, 48.0])
def test_an_angled_tip_springs_into_a_side_branch_that_a_curved_tip_passes(start_mm):
    """The angled tip reaches further across the lumen than the vessel is wide, so the wall
    holds it pressed flat until the ostium, where it springs in and the pushed wire follows;
    the curved 45° tip (the same bend, in the plate) reaches 1.2 mm off the shaft and the
    pushed wire goes on up the vessel (measured: 26 mm short at both starts)."""
    curved = _pushed_into_side_branch(["backend.wire.tip_model=planar"], start_mm)
    angled = _pushed_into_side_branch(["backend/wire=angled"], start_mm)
    assert angled < 4.0 < 20.0 < curved, (angled, curved)


def test_the_expert_enters_a_60_degree_side_branch_with_the_angled_wire():
    from vasctk.bench.reach import _fork, _on, _successes

    env = _on(_fork(0, 60, +1, trunk_goes_on=True), 150, ("backend/wire=angled",))
    assert _successes(env, range(2)) >= 1  # reach.forks: 4 of 4 (standard wire: 0 of 4)
    env.close()


def test_a_robot_that_stalls_lets_the_angled_tip_into_a_90_degree_side_branch():
    """backend/wire=angled stalls the robot at 2e-3 N; pushing on at up to 0.5 N (the
    standard robot), the expert entered a 90° side branch in 0 of 4 episodes (4 of 4 with
    the stall; reach.forks, 2026-12-16)."""
    from vasctk.bench.reach import _fork, _on, _successes

    tree = _fork(0, 90, +1, trunk_goes_on=True)
    stalls = _on(tree, 150, ("backend/wire=angled",))
    assert _successes(stalls, range(2)) >= 1
    stalls.close()
    pushes = _on(tree, 150, ("backend/wire=angled", "backend.wire.robot_max_force=5e5"))
    assert _successes(pushes, range(2)) == 0
    pushes.close()


def test_the_wire_presets_compose_and_a_bad_tip_shape_names_the_fix():
    from vasctk.bench.torsion import straight_vessel

    angled = compose(["backend/wire=angled"]).backend.wire
    assert (angled.tip_shape, angled.tip_model, angled.substeps) == ("angled", "planar", 24)
    assert angled.robot_max_force == 2000.0
    standard = compose([]).backend.wire
    assert (standard.tip_shape, standard.tip_model, standard.substeps) == ("arc", "rolled", 12)
    with pytest.raises(ValueError, match=r"tip_shape='hooked'.*arc.*angled"):
        compose(["backend.wire.tip_shape=hooked"])  # refused while composing
    bad = compose([]).backend.wire
    bad.tip_shape = "hooked"  # a wire built in code: the backend checks it
    with pytest.raises(ValueError, match=r"tip_shape='hooked'.*arc.*angled"):
        PyBulletBackend(straight_vessel(), bad)


def test_the_expert_reaches_the_arch_branches_that_always_forward_misses():
    """The arch's second and third branches leave the outer curve 50-55° off the trunk's
    course; pushing on runs round the arch into the closed root (measured, 10 episodes, seeds
    20000+: expert 90 / 100 %, always-forward 0 / 10 %; seed 20000 here: 111 / 77 steps)."""
    from vasctk.evaluation.episodes import run_episode
    from vasctk.evaluation.expert import ExpertPolicy

    for target in (1, 2):
        cfg = compose(
            ["phantom=arch", f"phantom.target={target}", "obs=state", "env.max_steps=300"]
        )
        env = make_env(cfg)
        expert = run_episode(env, ExpertPolicy(), 20000)
        forward = run_episode(env, lambda obs: 0, 20000)
        env.close()
        assert expert.success and not forward.success, (target, expert.steps, forward.progress)
        assert expert.progress > forward.progress


def test_a_shaft_of_longer_proximal_links_is_as_long_with_fewer_links_and_still_steers():
    """backend.wire.proximal_link_length (the default 6): 4 mm links within distal_length
    (30 mm) of the tip, 6 mm behind it. Measured (docs/physics.md): 37 → 27 shaft links on
    fig1, 1.5x the env steps/s, and the expert's reach on fig1, fig8, the arch and the Y
    forks unchanged against backend/wire=uniform."""
    from vasctk.phantoms import load

    tree = load(compose(["phantom=fig1"]).phantom)
    uniform_cfg = compose(["backend/wire=uniform"]).backend.wire
    assert uniform_cfg.proximal_link_length == 0.0
    cfg = compose(["backend.wire.proximal_link_length=6"]).backend.wire
    assert cfg == compose([]).backend.wire  # the default
    uniform, graded = PyBulletBackend(tree, uniform_cfg), PyBulletBackend(tree, cfg)
    assert graded.n_shaft < uniform.n_shaft - 8
    assert graded.wire_length >= uniform.wire_length - 6.0 >= 100.0
    lengths = graded._shaft_lengths
    assert set(lengths) == {4.0, 6.0} and lengths[-8:].tolist() == [4.0] * 8  # distal 30 mm
    uniform.close()
    graded.close()
    assert _expert_successes(["phantom=fig1", "backend.wire.proximal_link_length=6"], range(2)) == 2
    with pytest.raises(ValueError, match=r"proximal_link_length=-1\.0: use 0"):
        PyBulletBackend(tree, compose(["backend.wire.proximal_link_length=-1"]).backend.wire)


def test_the_introducer_on_the_plate_counts_as_lumen_so_the_robot_is_not_held_there():
    """A plate whose outset lies inside it (a user's mask need not start at the edge): the
    shaft lies in the introducer over the plate, which must not read as a wall crossing."""
    tree = VesselTree.from_branches(
        "inner_outset",
        [Branch(np.array([[75.0, 40.0], [75.0, 120.0]]), 2.0, None)],
        targets_mm=[(75.0, 110.0)],
    )
    cfg = compose(["obs=state", "env.max_steps=200", HELD])
    backend = PyBulletBackend(tree, cfg.backend.wire)
    env = assemble(tree, backend, cfg)
    env.reset(seed=0)
    assert tree.beyond_the_lumen(env.telemetry.wire_points) < 0.0
    rng = np.random.default_rng(0)
    for i in range(60):
        res = env.step(int(rng.integers(10)))
        if res.terminated or res.truncated:
            env.reset(seed=i)
    env.close()
    assert backend.held_steps == 0
