"""Which targets the scripted expert reaches (docs/physics.md): fork shapes, the built-in
phantoms, the anatomy sets, and solver blow-ups under random actions by substep count."""

from __future__ import annotations

import numpy as np

from ..config.compose import compose
from ..env.backends import make_backend
from ..env.core import GuidewireEnv
from ..env.make import assemble, make_env
from ..evaluation.episodes import run_episode
from ..evaluation.expert import ExpertPolicy
from ..phantoms import ANATOMY_SETS
from ..phantoms.drawn import DRAWN_PLATES
from ..phantoms.mask import from_mask, sharp_corner_mask
from ..phantoms.tree import Branch, VesselTree


def _fork(left_deg: float, right_deg: float, side: int, trunk_goes_on: bool) -> VesselTree:
    """A vessel up to a fork at (75, 60) and daughters at ``-left_deg`` / ``+right_deg``;
    the target 40 mm into the daughter on ``side`` (+1 right). With ``trunk_goes_on`` the
    vessel continues straight past the fork: a side branch."""
    fork = np.array([75.0, 60.0])
    top = np.array([75.0, 130.0]) if trunk_goes_on else fork
    branches = [Branch(np.array([[75.0, 0.0], top]), 2.2, None)]
    angles = [np.radians(right_deg)] if trunk_goes_on else [-np.radians(left_deg),
                                                            np.radians(right_deg)]  # fmt: skip
    for a in angles:
        d = np.array([np.sin(a), np.cos(a)])
        branches.append(Branch(np.array([fork, fork + 50 * d]), 1.9, 0))
    a = np.radians(right_deg) if side > 0 else -np.radians(left_deg)
    target = fork + 40 * np.array([np.sin(a), np.cos(a)])
    return VesselTree.from_branches("fork", branches, targets_mm=[tuple(target)])


def _successes(env, seeds: range, max_aim_deg: float = 40.0) -> int:
    expert = ExpertPolicy(max_aim_deg=max_aim_deg)
    return sum(run_episode(env, expert, s).success for s in seeds)


def _on(tree: VesselTree, max_steps: int, overrides: tuple[str, ...] = ()) -> GuidewireEnv:
    cfg = compose(["obs=state", f"env.max_steps={max_steps}", *overrides])
    return assemble(tree, make_backend(cfg.backend, tree), cfg)


def forks(
    seeds: int = 4, overrides: tuple[str, ...] = (), max_aim_deg: float = 40.0
) -> dict[str, str]:
    """The expert's entries into side branches and Y-fork daughters; ``overrides`` change the
    wire (e.g. ``("backend.wire.tip_model=planar",)``, docs/physics.md)."""
    out = {}

    def successes(env) -> str:
        return f"{_successes(env, range(seeds), max_aim_deg)}/{seeds}"

    for angle in (30, 45, 60, 90):
        env = _on(_fork(0, angle, +1, trunk_goes_on=True), 150, overrides)
        out[f"side branch {angle} deg"] = successes(env)
        env.close()
    for left, right, sides in ((30, 30, (-1, 1)), (45, 45, (-1, 1)), (20, 50, (-1, 1)),
                               (10, 60, (1,))):  # fmt: skip
        for side in sides:
            env = _on(_fork(left, right, side, trunk_goes_on=False), 150, overrides)
            deg = right if side > 0 else -left
            out[f"Y -{left}/+{right} deg, into {deg:+d}"] = successes(env)
            env.close()
    return out


def phantoms(
    seeds: int = 8, overrides: tuple[str, ...] = (), max_aim_deg: float = 40.0
) -> dict[str, str]:
    cases = [(name, [f"phantom={name}"], seeds) for name in ("fig1", "fig8")]
    cases.append(("straight", ["phantom=straight"], seeds // 2))
    # the arch's three side branches (docs/physics.md)
    cases += [(f"arch, branch {t}", ["phantom=arch", f"phantom.target={t}"], seeds // 2)
              for t in range(3)]  # fmt: skip
    out = {}
    for label, phantom, n in cases:
        env = make_env(compose([*phantom, "obs=state", "env.max_steps=400", *overrides]))
        out[label] = f"{_successes(env, range(n), max_aim_deg)}/{n}"
        env.close()
    return out


def drawn_plates(seeds: int = 8, overrides: tuple[str, ...] = ()) -> dict[str, str]:
    """The expert on plates drawn as masks ([`vasctk.phantoms.drawn`][vasctk.phantoms.drawn]:
    siphons, S-bends, a hairpin, a tortuous vessel, side branches, an arch), 500-step episodes."""
    out = {}
    for name, draw in DRAWN_PLATES.items():
        img, outset, target = draw()
        env = _on(from_mask(img, outset, [target]), 500, overrides)
        out[f"drawn: {name}"] = f"{_successes(env, range(seeds))}/{seeds}"
        env.close()
    return out


def anatomy_sets(
    targets: int = 3, seeds: int = 2, overrides: tuple[str, ...] = (), max_aim_deg: float = 40.0
) -> dict[str, str]:
    reached = total = 0
    for split in ("train", "val", "test"):
        for s in ANATOMY_SETS[split][:3]:
            for t in range(targets):
                env = make_env(compose(["phantom=straight", f"phantom.name=proc{s}",
                                        f"phantom.target={t}", "obs=state",
                                        "env.max_steps=400", *overrides]))  # fmt: skip
                reached += int(_successes(env, range(seeds), max_aim_deg) == seeds)
                total += 1
                env.close()
    return {"anatomy sets: (anatomy, target) pairs reached in every episode": f"{reached}/{total}"}


def blow_ups(
    actions: int = 2000, overrides: tuple[str, ...] = (), substeps: tuple[int, ...] = (8, 12)
) -> dict[str, int]:
    """Blow-ups left after the reruns at finer substeps (``backend.wire.max_refinements``;
    pass ``backend.wire.max_refinements=0`` in ``overrides`` for the solver alone)."""
    out = {}
    for n_sub in substeps:
        env = make_env(compose(["phantom=fig8", "obs=state", "env.max_steps=300", *overrides,
                                f"backend.wire.substeps={n_sub}"]))  # fmt: skip
        rng = np.random.default_rng(0)
        env.reset(seed=3)
        n = 0
        for _ in range(actions):
            res = env.step(int(rng.integers(10)))
            n += "diverged" in res.info
            if res.terminated or res.truncated:
                env.reset(seed=int(rng.integers(1000)))
        env.close()
        out[f"fig8 blow-ups per {actions} random actions, {n_sub} substeps"] = n
    return out


def wall_crossing(
    masks: int = 3,
    random_actions: int = 1000,
    expert_steps: int = 1600,
    overrides: tuple[str, ...] = (),
) -> dict:
    """On hand-traced masks with sharp corners: how far (mm) any wire point got beyond the
    lumen (the model's radius), the blow-ups, and the steps in which the robot was held at
    a wall (``backend.wire.wall_limit_mm``), under random actions and the expert."""
    worst, diverged, steps, held = {"random": 0.0, "expert": 0.0}, 0, 0, 0
    for m in range(masks):
        img, outset, target = sharp_corner_mask(m)
        tree = from_mask(img, outset, [target])
        env = _on(tree, 400, overrides)
        for kind, budget in (("random", random_actions), ("expert", expert_steps)):
            rng, n, ep = np.random.default_rng(m), 0, 0
            while n < budget:
                obs, _ = env.reset(seed=ep)
                expert = ExpertPolicy()
                expert.bind(env)
                ep += 1
                while n < budget:
                    action = expert(obs) if kind == "expert" else int(rng.integers(10))
                    res = env.step(action)
                    obs, n = res.observation, n + 1
                    if "diverged" in res.info:
                        diverged += 1
                    else:
                        points = env.telemetry.wire_points
                        assert points is not None  # a simulator's
                        beyond = tree.beyond_the_lumen(points)
                        worst[kind] = max(worst[kind], beyond)
                    if res.terminated or res.truncated:
                        break
            steps += n
        held += getattr(env.backend, "held_steps", 0)  # the simulators count them
        env.close()
    return {
        "sharp-corner masks: mm beyond the lumen, random actions": round(worst["random"], 2),
        "sharp-corner masks: mm beyond the lumen, expert": round(worst["expert"], 2),
        f"sharp-corner masks: blow-ups in {steps} actions": diverged,
        f"sharp-corner masks: steps held at a wall in {steps} actions": held,
    }


ANGLED = ("backend/wire=angled",)
MUJOCO = ("backend=mujoco",)


def run() -> dict:
    # every measure on both simulators, side by side (docs/physics.md, "MuJoCo")
    mujoco = {
        **forks(overrides=MUJOCO),
        **phantoms(overrides=MUJOCO),
        **drawn_plates(overrides=MUJOCO),
        **anatomy_sets(overrides=MUJOCO),
        **blow_ups(overrides=MUJOCO, substeps=(15, 30)),
        **wall_crossing(overrides=MUJOCO),
    }
    angled = {
        **forks(overrides=ANGLED),
        **phantoms(overrides=ANGLED),
        **drawn_plates(overrides=ANGLED),
        **anatomy_sets(overrides=ANGLED),
        **blow_ups(overrides=ANGLED, substeps=(24,)),
    }
    return {
        **forks(),
        **phantoms(),
        **drawn_plates(),
        **anatomy_sets(),
        **blow_ups(),
        **{
            f"{k}, no reruns": v
            for k, v in blow_ups(overrides=("backend.wire.max_refinements=0",)).items()
        },
        **wall_crossing(),
        **{
            f"{k}, robot held at the walls": v
            for k, v in wall_crossing(overrides=("backend.wire.wall_limit_mm=0.2",)).items()
        },
        **{f"angled wire: {k}": v for k, v in angled.items()},
        **{f"mujoco: {k}": v for k, v in mujoco.items()},
    }
