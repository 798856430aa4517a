"""Every schema in Hydra's ConfigStore: each config group's, and the root's.

The root schema is a config group of its own, ``schema/command`` at the global package:
``conf/config.yaml`` starts from its ``experiment`` option ([`Config`][vasctk.config.schema.Config],
what a run is and saves), and a command that extends the experiment with its arguments
(``vasctk eval run=...``) composes the same tree with its own option chosen
(``schema/command=eval``), so no schema is swapped for another while a command runs."""

from __future__ import annotations

from hydra.core.config_store import ConfigStore

from .backends import SerialBackendConfig
from .rewards import RewardConfig
from .schema import (
    ActionConfig,
    Config,
    ContinuousSACConfig,
    DiscreteSACConfig,
    EvalConfig,
    MujocoBackendConfig,
    ObsConfig,
    PhantomConfig,
    PyBulletBackendConfig,
    ReplayBackendConfig,
)

ROOT_GROUP = "schema/command"
EXPERIMENT = "experiment"  # the root option of the experiment alone


def register_root(schema: type) -> str:
    """Store ``schema`` (the experiment, or a command's node that extends it) as an option of
    the root group, named after it; returns the option (idempotent)."""
    name = EXPERIMENT if schema is Config else schema.__name__
    ConfigStore.instance().store(group=ROOT_GROUP, name=name, node=schema, package="_global_")
    return name


def register_configs() -> None:
    """Store the groups' schemas and the experiment's root option (idempotent)."""
    cs = ConfigStore.instance()
    register_root(Config)
    # under schema/<group>/, not <group>/: a group's option list (`algo=` in an error,
    # `--help`) offers what a user chooses, not the schemas its options extend
    for group, name, schema in (
        ("phantom", "phantom", PhantomConfig),
        ("backend", "pybullet", PyBulletBackendConfig),
        ("backend", "mujoco", MujocoBackendConfig),
        ("backend", "replay", ReplayBackendConfig),
        ("backend", "serial", SerialBackendConfig),
        ("obs", "obs", ObsConfig),
        ("action", "action", ActionConfig),
        ("reward", "reward", RewardConfig),
        ("algo", "discrete_sac", DiscreteSACConfig),
        ("algo", "continuous_sac", ContinuousSACConfig),
        ("eval", "eval", EvalConfig),
    ):
        cs.store(group=f"schema/{group}", name=name, node=schema)
