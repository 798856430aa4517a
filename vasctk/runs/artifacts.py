"""Read back what a training run wrote: its config and its agent at a checkpoint."""

from __future__ import annotations

import logging
from pathlib import Path

import yaml
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from ..algos import Agent, make_agent, resolve_device
from ..config.compose import compose_node, override_key
from ..config.migrate import apply_switches, migrate_overrides, migrate_saved
from ..config.schema import Config
from ..config.validate import validate
from . import checkpoint as ckpt

log = logging.getLogger(__name__)


def run_overrides(run_dir: Path) -> list[str]:
    """The command-line overrides the run was started with: ``overrides.yaml``, which the
    trainer writes once it owns the directory, or Hydra's ``.hydra/overrides.yaml`` for runs
    made before it existed."""
    saved = Path(run_dir) / "overrides.yaml"
    if not saved.is_file():
        saved = Path(run_dir) / ".hydra" / "overrides.yaml"
    if not saved.is_file():
        raise ckpt.CheckpointError(
            f"{run_dir} has no .hydra/overrides.yaml: give the directory of a `vasctk train` run"
        )
    return [o for o in yaml.safe_load(saved.read_text()) or [] if not o.startswith("resume=")]


def write_run_record(run_dir: Path, cfg: Config, overrides: list[str]) -> None:
    """What `vasctk eval`, `report` and `resume=` read back: the experiment's config (no
    command's arguments) and its command-line overrides, written once the trainer owns the
    directory."""
    (Path(run_dir) / "config.yaml").write_text(OmegaConf.to_yaml(OmegaConf.structured(cfg)))
    (Path(run_dir) / "overrides.yaml").write_text(OmegaConf.to_yaml(OmegaConf.create(overrides)))


def load_run_config(run_dir: Path, extra: list[str] | None = None):
    """The run's own typed config: the values it saved in ``config.yaml`` when it started,
    with ``extra`` overrides (``eval=split``, ``train.total_steps=...``) applied on top.

    Values come from the saved file, not from today's ``conf/``, so editing a preset or a
    default later does not change what an old run reloads. The run's group choices and
    ``extra`` are composed first to get the schema (and the groups ``extra`` switches);
    keys the saved file lacks (added to vasctk after the run) take today's defaults and are
    logged."""
    run_dir, extra = Path(run_dir), list(extra or [])
    overrides, switches = migrate_overrides(run_overrides(run_dir))
    node = compose_node(overrides + extra)
    apply_switches(node, switches)
    saved_path = run_dir / "config.yaml"
    if not saved_path.is_file():
        log.warning(
            "%s has no config.yaml: recomposed from its overrides and today's conf/", run_dir
        )
        return validate(OmegaConf.to_object(node))
    loaded = OmegaConf.load(saved_path)
    if not isinstance(loaded, DictConfig):
        raise ckpt.CheckpointError(
            f"{saved_path} holds no config (a list): delete it to recompose the run"
        )
    saved = migrate_saved(loaded)
    # a group this command switches (backend=mujoco, phantom=mask) brings keys the run's
    # own choice did not have: those take the new group's defaults, not because the run
    # predates them
    keys = [override_key(o) for o in extra]
    switched = tuple(k.replace("/", ".") + "." for k in keys if "." not in k)
    missing = sorted(
        k for k in set(_leaves(node)) - set(_leaves(saved)) if not k.startswith(switched)
    )
    if missing:
        log.info("%s/config.yaml predates %s: today's defaults used", run_dir, ", ".join(missing))
    for key in keys:  # what this command changes wins over the saved value
        parent, _, leaf = key.rpartition(".")
        holder = OmegaConf.select(saved, parent) if parent else saved
        if isinstance(holder, DictConfig) and leaf in holder:
            holder.pop(leaf)
    try:
        merged = OmegaConf.merge(node, saved)
    except OmegaConfBaseException as e:
        raise ckpt.CheckpointError(
            f"{saved_path} does not fit this vasctk's config schema ({e}); evaluate it with "
            "the vasctk version that made it"
        ) from e
    return validate(OmegaConf.to_object(merged))


def _leaves(node, prefix: str = "") -> list[str]:
    out = []
    for key in node:
        value = node[key] if not OmegaConf.is_missing(node, key) else None
        path = f"{prefix}{key}"
        out += _leaves(value, path + ".") if isinstance(value, DictConfig) else [path]
    return out


def resolve_checkpoint(run_dir: Path, name: str) -> str:
    """``best`` falls back to ``last`` for a run that never evaluated during training."""
    if name == "best" and not (Path(run_dir) / "checkpoints" / "best.pt").is_file():
        why = _why_no_best(run_dir)
        log.warning("%s has no checkpoints/best.pt (%s): using last", run_dir, why)
        return "last"
    return name


def _why_no_best(run_dir: Path) -> str:
    """Why a run has no best checkpoint: it was never meant to evaluate, it stopped before
    its first evaluation, or the file went missing after it evaluated."""
    try:
        every = int(OmegaConf.load(Path(run_dir) / "config.yaml").train.eval_every)
    except (OSError, ValueError, TypeError, AttributeError, OmegaConfBaseException):
        # an unreadable config is reported when the run's config is loaded
        return "its config does not say whether it evaluated during training"
    if every <= 0:
        return "train.eval_every=0: it never evaluated during training"
    metrics = Path(run_dir) / "metrics.parquet"
    try:
        import pandas as pd

        evaluated = metrics.is_file() and bool((pd.read_parquet(metrics).phase == "eval").any())
    except (OSError, ValueError, AttributeError):  # unreadable metrics: say what is known
        evaluated = False
    if evaluated:
        return "the run evaluated during training, so best.pt was deleted or not copied with it"
    return f"it stopped before its first evaluation at step {every}"


def load_agent(
    run_dir: Path, checkpoint: str = "last", device: str = "cpu"
) -> tuple[Agent, Config]:
    """The agent of ``checkpoints/<checkpoint>.pt`` (last, best or step_<N>) and the config."""
    run_dir = Path(run_dir)
    cfg = load_run_config(run_dir)
    path = run_dir / "checkpoints" / f"{resolve_checkpoint(run_dir, checkpoint)}.pt"
    return agent_from(ckpt.read(path), path, cfg, device), cfg


def agent_from(blob: dict, path: Path, cfg: Config, device: str = "cpu") -> Agent:
    """The agent a checkpoint ``blob`` (read from ``path``) holds, under the run's ``cfg``;
    a checkpoint of another algorithm or other networks is named as such."""
    run_dir = Path(path).parent.parent
    meta = blob["meta"]
    lacking = [k for k in ("algo", "obs_shape", "action_size") if k not in meta]
    if lacking:
        raise ckpt.CheckpointError(
            f"checkpoint {path} lacks {', '.join(lacking)} in its meta; it is damaged"
        )
    if meta["algo"] != cfg.algo.name:
        raise ckpt.CheckpointError(
            f"checkpoint {path} was written by algo={meta['algo']}, but {run_dir}/config.yaml "
            f"says algo={cfg.algo.name}: the checkpoint belongs to another run; put it back "
            "in its own run directory"
        )
    agent = make_agent(
        cfg.algo, tuple(meta["obs_shape"]), meta["action_size"], resolve_device(device)
    )
    try:
        ckpt.restore(blob, agent, restore_rng=False)
    except (RuntimeError, KeyError, TypeError, ValueError) as e:  # shapes or names unfit
        raise ckpt.CheckpointError(
            f"checkpoint {path} does not fit the networks {run_dir}/config.yaml describes "
            f"({str(e).splitlines()[0]}): it belongs to another run or another vasctk"
        ) from None
    return agent
