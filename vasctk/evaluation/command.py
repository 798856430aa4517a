"""`vasctk eval`: evaluate a run's checkpoint (or a scripted policy) under a protocol."""

from __future__ import annotations

import hashlib
import logging
import re
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from ..env.backends import episodes_held
from ..runs import checkpoint as ckpt
from ..runs.artifacts import load_agent, load_run_config, resolve_checkpoint
from .interval import rate_with_interval, success_interval
from .policies import agent_policy, scripted
from .protocols import Case, cases, run_cases, select_checkpoint, write_outputs

if TYPE_CHECKING:
    from ..config.schema import Config

log = logging.getLogger(__name__)

# what an eval command may change in the run's own config
EVAL_OVERRIDES = ("eval", "device=", "backend", "+backend")
# another plate than the run's: a transfer evaluation (eval/plate-<plate>-<checkpoint>/)
PLATE_OVERRIDES = ("phantom=", "phantom.", "+phantom")
HYDRA_ARGS = ("hydra.", "hydra/")  # Hydra's own, not the run's
# scripted policies evaluated beside a policy on a plate it never saw, on the same episodes
BASELINES = ("expert", "forward", "random")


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
    own = cfg = load_run_config(run_dir, given)
    plate = _with_plate_name([o for o in overrides if o.startswith(PLATE_OVERRIDES)])
    if plate:
        cfg = load_run_config(run_dir, given + plate)
        if cfg.phantom == own.phantom:  # the run's own plate (as the robot path passes it)
            plate = []
    given += plate
    _refuse_changes_to_the_run(run, run_dir, given, cfg, overrides)
    ev = cfg.eval
    discrete = cfg.action.kind == "discrete"

    def policy_for(name: str):
        agent, _ = load_agent(run_dir, name, device=cfg.device if cfg.device != "auto" else "cpu")
        return agent_policy(agent, discrete, stochastic=ev.stochastic)

    # on backend=replay the recording is the plate: its own episodes, each once (the plate
    # path's scripted baselines would only follow the recording again)
    if plate and episodes_held(cfg.backend) is None:
        return _evaluate_on_a_plate(
            run_dir, cfg, own.phantom.name, chosen, [o for o in given if o not in plate],
            policy_for, progress, video,
        )  # fmt: skip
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


def _with_plate_name(plate: list[str]) -> list[str]:
    """``phantom=<group>`` names its plate too: a run's preset may set ``phantom.name``
    (``set:mixed_train``), which would otherwise win over the group's own name."""
    group = next((o.split("=", 1)[1] for o in plate if o.lstrip("+").startswith("phantom=")), None)
    if group is None or any(o.lstrip("+").startswith("phantom.name=") for o in plate):
        return plate
    from ..config.compose import compose

    return [*plate, f"phantom.name={compose([f'phantom={group}']).phantom.name}"]


def plate_label(cfg: Config) -> str:
    """A plate's name for folders and titles: a mask by its file's name."""
    if cfg.phantom.name == "mask":
        return "mask_" + re.sub(r"[^A-Za-z0-9._]+", "", Path(cfg.phantom.mask_path).stem)
    return re.sub(r"[^A-Za-z0-9._]+", "", cfg.phantom.name)


def plate_cases(cfg: Config) -> list[Case]:
    """Every target of ``cfg``'s plate, ``eval.episodes`` episodes each (seeds eval.seed +
    1000 · target onwards, as eval=split numbers them)."""
    from .. import phantoms

    if cfg.phantom.name.startswith("set:"):
        raise ValueError(
            f"phantom.name={cfg.phantom.name}: a transfer evaluation is on one plate; "
            "evaluate anatomy sets with eval=split"
        )
    tree = phantoms.load(cfg.phantom)
    episodes = cfg.eval.episodes
    return [
        Case(
            "plate",
            cfg.phantom.name,
            t,
            tuple(cfg.eval.seed + 1000 * t + i for i in range(episodes)),
        )
        for t in range(len(tree.targets))
    ]


def selected_on_val(run_dir: Path) -> str | None:
    """The checkpoint the run's latest eval=split selection chose on val, if any."""
    tables = sorted(
        (run_dir / "eval").glob("split-*/selection.csv"), key=lambda p: p.stat().st_mtime
    )
    if not tables:
        return None
    table = pd.read_csv(tables[-1])
    best = table.sort_values(["val_success", "val_progress"], ascending=False, kind="stable")
    return str(best.iloc[0]["checkpoint"])


def _evaluate_on_a_plate(
    run_dir: Path, cfg: Config, trained_on: str, chosen: str | None, eval_overrides: list[str],
    policy_for, progress: bool, video: bool,
) -> pd.DataFrame:  # fmt: skip
    """The run's policy on a plate it never saw (every target of it), and the scripted
    baselines on the same episodes: ``eval/plate-<plate>-<checkpoint>/``."""
    if chosen is None:
        chosen = selected_on_val(run_dir)
        if chosen is not None:
            log.info("checkpoint %s: the one the run's eval=split selected on val", chosen)
        else:
            chosen = resolve_checkpoint(run_dir, cfg.eval.checkpoint)
    label = plate_label(cfg)
    name = evaluation_name(f"plate-{label}", chosen, eval_overrides)
    out_dir = run_dir / "eval" / name
    case_list = plate_cases(cfg)
    log.info(
        "transfer evaluation: a policy trained on %s, on the plate %s it never saw (%d targets, "
        "%d episodes each)", trained_on, label, len(case_list), cfg.eval.episodes,
    )  # fmt: skip
    video_dir = out_dir / "videos" if video else None
    episodes = run_cases(cfg, policy_for(chosen), case_list, chosen, progress, video_dir)
    episodes["phantom"] = label
    episodes.insert(0, "checkpoint", chosen)
    episodes.insert(1, "backend", cfg.backend.name)
    title = f"{cfg.algo.name} trained on {trained_on}, on the unseen plate {label}, {chosen}"
    summary = write_outputs(out_dir, episodes, title)
    _log_summary(summary, out_dir)
    rows = [_success_row(chosen, episodes)]
    for baseline in BASELINES:
        policy = scripted(baseline, cfg.action.kind == "discrete", seed=cfg.eval.seed)
        eps = run_cases(cfg, policy, case_list, baseline, progress)
        eps["phantom"] = label
        eps.insert(0, "checkpoint", f"scripted:{baseline}")
        write_outputs(out_dir / "baselines" / baseline, eps, f"scripted '{baseline}' on {label}")
        rows.append(_success_row(f"scripted:{baseline}", eps))
    table = pd.DataFrame(rows)
    table.to_csv(out_dir / "policies.csv", index=False)
    with (out_dir / "summary.md").open("a") as f:
        f.write("\n## The same episodes, each policy\n\n")
        f.write("| policy | episodes | success [Wilson 95 % CI] |\n|---|---|---|\n")
        for r in rows:
            share = rate_with_interval(r["successes"], r["episodes"])
            f.write(f"| {r['policy']} | {r['episodes']} | {share} |\n")
    for r in rows:
        log.info(
            "%s on %s: %.0f%% of %d episodes", r["policy"], label, 100 * r["success"], r["episodes"]
        )
    return episodes


def _success_row(policy: str, episodes: pd.DataFrame) -> dict:
    s = success_interval(episodes["success"])
    return {"policy": policy, "episodes": s["episodes"], "successes": s["successes"],
            "success": s["mean"], "ci_low": s["mean_low"], "ci_high": s["mean_high"]}  # fmt: skip


def _refuse_changes_to_the_run(
    run: str, run_dir: Path, given: list[str], cfg: object, overrides: list[str]
) -> None:
    """Any other override (``phantom=fig8``, ``obs.image_size=96``) would have been dropped,
    and the evaluation silently made under the run's own settings. One that agrees with the
    run (the same serial settings as at training) is harmless; one that changes it stops."""
    foreign = [
        o for o in overrides if not o.startswith(EVAL_OVERRIDES + PLATE_OVERRIDES + HYDRA_ARGS)
    ]
    changed = [o for o in foreign if load_run_config(run_dir, [*given, o]) != cfg]
    if changed:
        raise ValueError(
            f"vasctk eval run={run}: {' '.join(changed)} would change the run's own settings, "
            "which an evaluation keeps (it reloads the run's config.yaml); it takes eval.*, "
            "device=, backend=..., video= and another plate (phantom=...: a transfer "
            "evaluation) only. Drop the override, or train a run with it"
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
    n = summary.groupby("split")["n"].first()
    for split, row in wide.iterrows():
        success = rate_with_interval(round(row["success"] * n[split]), n[split])
        log.info(
            "%s: success %s (Wilson 95 %% CI, %d episodes), progress %.2f, steps %.0f, "
            "reward/step %.2f%s",
            split, success, n[split], row["progress"], row["steps"], row["reward_per_step"],
            "" if pd.isna(row.get("action_agreement")) else
            f", agreement with the recorded actions {100 * row['action_agreement']:.0f}%",
        )  # fmt: skip
    log.info("-> %s", out_dir)
