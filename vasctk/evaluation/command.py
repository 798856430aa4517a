"""`vasctk eval`: evaluate a run's checkpoint (or a scripted policy) under a protocol."""

from __future__ import annotations

import hashlib
import logging
import re
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from ..runs import checkpoint as ckpt
from ..runs.artifacts import load_agent, load_run_config, resolve_checkpoint
from .policies import agent_policy, scripted
from .protocols import cases, run_cases, select_checkpoint, write_outputs

if TYPE_CHECKING:
    from ..config.schema import Config

log = logging.getLogger(__name__)

# what an eval command may change in the run's own config
EVAL_OVERRIDES = ("eval", "device=", "backend", "+backend")
HYDRA_ARGS = ("hydra.", "hydra/")  # Hydra's own, not the run's


def resolve_run(run: str) -> tuple[Path, str | None]:
    """``run=<run dir>`` or ``run=<run dir>/checkpoints/<name>.pt``."""
    path = Path(run)
    if path.suffix == ".pt":
        run_dir = path.parent.parent
        if not path.is_file():
            raise ckpt.CheckpointError(f"run={run}: no such checkpoint file")
        if path.parent.name != "checkpoints" or not (run_dir / "config.yaml").is_file():
            raise ckpt.CheckpointError(
                f"run={run}: this checkpoint is not in a run's checkpoints/ folder (a run "
                "directory holds config.yaml and checkpoints/<name>.pt), so the settings it "
                "was trained with are unknown; give <run dir>/checkpoints/<name>.pt"
            )
        return run_dir, path.stem
    if not path.is_dir():
        raise ckpt.CheckpointError(f"run={run}: no such run directory")
    return path, None


def saved_checkpoints(run_dir: Path) -> list[str]:
    names = sorted(p.stem for p in (run_dir / "checkpoints").glob("step_*.pt"))
    if (run_dir / "checkpoints" / "last.pt").is_file() and not names:
        names = ["last"]
    if not names:
        raise ckpt.CheckpointError(f"{run_dir}/checkpoints holds no checkpoint to evaluate")
    return names


def _name_part(override: str) -> str:
    key, _, value = override.lstrip("+").partition("=")
    key = key.removeprefix("eval.").removeprefix("backend.")
    return re.sub(r"[^A-Za-z0-9._]+", "", f"{key}{value}" if key != "eval" else value)


def evaluation_name(protocol: str, checkpoint: str, overrides: list[str]) -> str:
    """The folder of one evaluation: ``paper-best``, and with overrides (another seed, a
    replayed recording) their gist, so that one evaluation never overwrites another:
    ``paper-best-seed20000-episodes20``. Long ones end in a hash of the whole."""
    parts = [_name_part(o) for o in overrides if not o.startswith(("eval=", "device="))]
    suffix = "-".join(p for p in parts if p)
    if len(suffix) > 60:
        digest = hashlib.sha1(" ".join(sorted(overrides)).encode()).hexdigest()[:8]
        suffix = f"{suffix[:50]}-{digest}"
    return f"{protocol}-{checkpoint}" + (f"-{suffix}" if suffix else "")


def evaluate_run(
    run: str, overrides: list[str], progress: bool = True, video: bool = False
) -> pd.DataFrame:
    run_dir, chosen = resolve_run(run)
    given = [o for o in overrides if o.startswith(EVAL_OVERRIDES)]
    cfg = load_run_config(run_dir, given)
    _refuse_changes_to_the_run(run, run_dir, given, cfg, overrides)
    ev = cfg.eval
    discrete = cfg.action.kind == "discrete"

    def policy_for(name: str):
        agent, _ = load_agent(run_dir, name, device=cfg.device if cfg.device != "auto" else "cpu")
        return agent_policy(agent, discrete, stochastic=ev.stochastic)

    selection = None
    if chosen is None and ev.select_checkpoint:
        chosen, selection = select_checkpoint(cfg, saved_checkpoints(run_dir), policy_for, progress)
        log.info("selected checkpoint %s on val", chosen)
    elif chosen is None:
        chosen = resolve_checkpoint(run_dir, ev.checkpoint)
    name, title = evaluation_name(ev.name, chosen, given), f"{cfg.algo.name} on eval={ev.name}"
    trained_on = load_run_config(run_dir, []).backend.name
    if cfg.backend.name != trained_on:
        # a policy evaluated in another simulator than it learned in: a sim-to-sim transfer
        name = f"transfer-{trained_on}-to-{cfg.backend.name}-{name}"
        title += f", trained on backend={trained_on}, evaluated on backend={cfg.backend.name}"
        log.info(
            "transfer evaluation: trained on %s, evaluated on %s", trained_on, cfg.backend.name
        )
    out_dir = run_dir / "eval" / name
    video_dir = out_dir / "videos" if video else None
    episodes = run_cases(cfg, policy_for(chosen), cases(cfg), chosen, progress, video_dir)
    episodes.insert(0, "checkpoint", chosen)
    episodes.insert(1, "backend", cfg.backend.name)
    summary = write_outputs(out_dir, episodes, f"{title}, {chosen}")
    if selection is not None:
        selection.to_csv(out_dir / "selection.csv", index=False)
    _log_summary(summary, out_dir)
    return episodes


def _refuse_changes_to_the_run(
    run: str, run_dir: Path, given: list[str], cfg: object, overrides: list[str]
) -> None:
    """Any other override (``phantom=fig8``, ``obs.image_size=96``) would have been dropped,
    and the evaluation silently made under the run's own settings. One that agrees with the
    run (the same serial settings as at training) is harmless; one that changes it stops."""
    foreign = [o for o in overrides if not o.startswith(EVAL_OVERRIDES + HYDRA_ARGS)]
    changed = [o for o in foreign if load_run_config(run_dir, [*given, o]) != cfg]
    if changed:
        raise ValueError(
            f"vasctk eval run={run}: {' '.join(changed)} would change the run's own settings, "
            "which an evaluation keeps (it reloads the run's config.yaml); it takes eval.*, "
            "device=, backend=... and video= only. Drop the override, or train a run with it"
        )


def evaluate_scripted(
    cfg: Config, name: str, out_dir: Path, progress: bool = True, video: bool = False
) -> pd.DataFrame:
    """The scripted policy ``name`` (expert, forward, random, ...) under ``cfg.eval``."""
    policy = scripted(name, cfg.action.kind == "discrete", seed=cfg.eval.seed)
    video_dir = out_dir / "videos" if video else None
    episodes = run_cases(cfg, policy, cases(cfg), name, progress, video_dir)
    episodes.insert(0, "checkpoint", f"scripted:{name}")
    summary = write_outputs(out_dir, episodes, f"scripted policy '{name}', eval={cfg.eval.name}")
    _log_summary(summary, out_dir)
    return episodes


def _log_summary(summary: pd.DataFrame, out_dir: Path) -> None:
    wide = summary.pivot(index="split", columns="metric", values="mean")
    for split, row in wide.iterrows():
        log.info(
            "%s: success %.0f%%, progress %.2f, steps %.0f, reward/step %.2f%s",
            split, 100 * row["success"], row["progress"], row["steps"], row["reward_per_step"],
            "" if pd.isna(row.get("action_agreement")) else
            f", agreement with the recorded actions {100 * row['action_agreement']:.0f}%",
        )  # fmt: skip
    log.info("-> %s", out_dir)
