"""Read back what a training run wrote: its config and its agent at a checkpoint."""

from __future__ import annotations

import logging
from pathlib import Path

import yaml

from ..algos import Agent, make_agent, resolve_device
from ..config.compose import compose
from . import checkpoint as ckpt

log = logging.getLogger(__name__)


def run_overrides(run_dir: Path) -> list[str]:
    """The command-line overrides the run was started with (Hydra's .hydra/overrides.yaml)."""
    saved = Path(run_dir) / ".hydra" / "overrides.yaml"
    if not saved.is_file():
        raise ckpt.CheckpointError(
            f"{run_dir} has no .hydra/overrides.yaml: give the directory of a `vasctk train` run"
        )
    return [o for o in yaml.safe_load(saved.read_text()) or [] if not o.startswith("resume=")]


def load_run_config(run_dir: Path, extra: list[str] | None = None):
    """The run's own typed config, recomposed from its overrides (plus ``extra``)."""
    return compose(run_overrides(run_dir) + list(extra or []))


def resolve_checkpoint(run_dir: Path, name: str) -> str:
    """``best`` falls back to ``last`` for a run that never evaluated during training."""
    if name == "best" and not (Path(run_dir) / "checkpoints" / "best.pt").is_file():
        log.warning("%s has no best.pt (no evaluation during training): using last", run_dir)
        return "last"
    return name


def load_agent(
    run_dir: Path, checkpoint: str = "last", device: str = "cpu"
) -> tuple[Agent, object]:
    """The agent of ``checkpoints/<checkpoint>.pt`` (last, best or step_<N>) and the config."""
    run_dir = Path(run_dir)
    cfg = load_run_config(run_dir)
    path = run_dir / "checkpoints" / f"{resolve_checkpoint(run_dir, checkpoint)}.pt"
    blob = ckpt.read(path)
    meta = blob["meta"]
    agent = make_agent(
        cfg.algo, tuple(meta["obs_shape"]), meta["action_size"], resolve_device(device)
    )
    ckpt.restore(blob, agent, restore_rng=False)
    return agent, cfg
