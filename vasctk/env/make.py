"""The composition root: a composed config in, an env out, every part built here once.

The backend is built from its config (``make_backend``: PyBullet, MuJoCo, a recording or the
serial robot), so the env, the rewards and the observations never learn which one is
behind them.
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial

from .. import phantoms
from ..config.schema import Config
from ..config.validate import validate
from ..phantoms.tracking import PathTracker
from ..phantoms.tree import VesselTree
from ..physics.backend import Backend
from .backends import make_backend
from .core import GuidewireEnv, Termination
from .multi import AnatomySetEnv, Env
from .rewards import make_reward
from .spaces import make_actions, make_observation


def make_env(cfg: Config) -> Env:
    """The env ``cfg`` describes: ``phantom.name=set:<train|val|test>`` gives an
    ``AnatomySetEnv`` over that anatomy set, anything else one
    [`GuidewireEnv`][vasctk.env.core.GuidewireEnv]."""
    validate(cfg)  # a config built or changed in code was never composed
    if cfg.phantom.name.startswith("set:"):
        return _anatomy_set_env(cfg)
    return _one_env(cfg)


def _one_env(cfg: Config) -> GuidewireEnv:
    if cfg.backend.calibrated_phantom():
        # the real plate is the calibrated one, whatever `phantom` says
        backend = make_backend(cfg.backend, None, cfg.action.kind)
        tree = backend.phantom
        tree.correct_path(cfg.phantom.target)
    else:
        tree = phantoms.load(cfg.phantom)
        backend = make_backend(cfg.backend, tree, cfg.action.kind)
    return assemble(tree, backend, cfg, target_index=cfg.phantom.target)


def force_threshold(cfg: Config) -> float:
    """The robot-wire force (N) above which a step is unsafe: ``env.force_threshold``, or the
    backend's calibration when it is not set."""
    if cfg.env.force_threshold is not None:
        return cfg.env.force_threshold
    return cfg.backend.unsafe_force()


def assemble(
    tree: VesselTree, backend: Backend, cfg: Config, target_index: int = 0
) -> GuidewireEnv:
    """A [`GuidewireEnv`][vasctk.env.core.GuidewireEnv] on ``tree`` and ``backend`` with the parts
    ``cfg`` names: actions, reward terms, termination, path tracker and observation."""
    unsafe = force_threshold(cfg)
    return GuidewireEnv(
        tree,
        backend,
        actions=make_actions(cfg.action, cfg.env.action_interval),
        reward=make_reward(cfg.reward, unsafe),
        termination=Termination.from_config(cfg.env, unsafe),
        tracker_for=partial(PathTracker, tree, target_radius_px=cfg.env.target_radius_px),
        observation_for=partial(make_observation, cfg.obs, tree),
        env=cfg.env,
        target_index=target_index,
    )


def _anatomy_set_env(cfg: Config) -> AnatomySetEnv:
    """One env per anatomy of the set (each its own physics world), with up to
    ``phantom.set_targets`` targets each."""
    set_name = cfg.phantom.name.split(":", 1)[1]
    envs, pairs = [], []
    for i, name in enumerate(phantoms.anatomy_set(set_name)):
        env = _one_env(replace(cfg, phantom=replace(cfg.phantom, name=name, target=0)))
        envs.append(env)
        n = min(cfg.phantom.set_targets, len(env.phantom.targets))
        pairs += [(i, t) for t in range(n)]
    return AnatomySetEnv(envs, pairs, cfg.phantom.set_order)
