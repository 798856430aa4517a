"""Compose the config tree from Python (tests, notebooks, the Gymnasium entry point)."""

from __future__ import annotations

from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, OmegaConf

from .. import CONF_DIR
from .schema import Config
from .store import ROOT_GROUP, register_configs, register_root
from .validate import validate


def override_key(override: str) -> str:
    """The key a command-line override sets: ``+a.b=1``, ``~a.b`` and ``a.b=1`` all set
    ``a.b``; a group choice (``backend=mujoco``, ``backend/wire=angled``) its group."""
    return override.split("=", 1)[0].lstrip("+~")


def compose_node(overrides: list[str] | None = None, schema: type = Config) -> DictConfig:
    """The config tree `vasctk` would build from these overrides, before typing; ``schema``: the
    experiment's [`Config`][vasctk.config.schema.Config] or a command's node that extends it
    ([`vasctk.config.commands`][vasctk.config.commands]), chosen as the root's option."""
    register_configs()
    overrides = [f"{ROOT_GROUP}={register_root(schema)}", *(overrides or [])]
    if GlobalHydra.instance().is_initialized():  # inside a running `vasctk` command
        return hydra_compose(config_name="config", overrides=overrides)
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        return hydra_compose(config_name="config", overrides=overrides)


def compose(overrides: list[str] | None = None, **groups: str | None) -> Config:
    """The typed config `vasctk` would build from these overrides, with config groups
    chosen by keyword first (``compose(["env.max_steps=200"], obs="state")``; None: the
    default option)."""
    chosen = [f"{k}={v}" for k, v in groups.items() if v is not None]
    return validate(OmegaConf.to_object(compose_node(chosen + list(overrides or []))))
