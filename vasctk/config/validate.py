"""Ranges of the numeric settings, checked once when a config is built (CLI and ``compose``).

The schemas fix each key's name and type; this table fixes what values make sense, so that
``algo.batch_size=0`` or ``algo.gamma=2`` stops at start with the key and its range, rather
than training on NaN losses and exiting 0. A key missing from a config group (e.g.
``algo.focal_tau`` under ``algo=sac``) is skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


class ConfigError(ValueError):
    """A value outside its allowed range; the message names the key and the range."""


@dataclass(frozen=True)
class Range:
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False  # True: low itself is not allowed
    high_open: bool = False

    def allows(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        above = v > self.low if self.low_open else v >= self.low
        below = v < self.high if self.high_open else v <= self.high
        return above and below

    def __str__(self) -> str:
        lo = "" if self.low == -math.inf else f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = "" if self.high == math.inf else f"{'<' if self.high_open else '<='} {self.high:g}"
        return " and ".join(s for s in (lo, hi) if s)


# experiment trackers (vasctk/train/loggers.py); metrics.parquet is written in every case
LOGGERS = ("csv", "tensorboard", "wandb", "mlflow")

# eval=split's anatomy sets (vasctk/phantoms/anatomy_sets.py)
ANATOMIES = ("thesis", "mixed")

# train.mode (vasctk/train/trainer.py)
TRAIN_MODES = ("async", "sync", "ray")

# the settings that take one of a few words, checked while composing (each implementation
# checks its own again for configs built in Python); a key missing from the chosen config
# group is skipped
CHOICES: dict[str, tuple[str, ...]] = {
    "train.mode": TRAIN_MODES,
    "train.host_memory": ("reuse", "release"),
    "train.actor_runtime": ("auto", "torch", "onnxruntime"),
    "train.buffer_storage": ("memmap", "memory"),
    "algo.aux_loss": ("focal", "ce", "none"),
    "algo.critic_loss": ("mse", "huber"),
    "algo.precision": ("fp32", "bf16", "auto"),
    "obs.kind": ("image", "state"),
    "action.kind": ("discrete", "continuous"),
    "phantom.set_order": ("cycle", "random"),
    "eval.name": ("paper", "split"),
    "eval.anatomies": ANATOMIES,
    "backend.order": ("sequential", "shuffle"),
    "backend.on_mismatch": ("follow", "strict"),
}

POSITIVE = Range(0.0, low_open=True)
AT_LEAST_1 = Range(1.0)
NON_NEGATIVE = Range(0.0)
FRACTION = Range(0.0, 1.0)

RULES: dict[str, Range] = {
    # training
    "train.total_steps": AT_LEAST_1,
    "train.num_collectors": AT_LEAST_1,
    "train.sync_every": AT_LEAST_1,
    "train.learner_threads": NON_NEGATIVE,
    "train.eval_every": NON_NEGATIVE,
    "train.eval_episodes": AT_LEAST_1,
    "train.checkpoint_every": NON_NEGATIVE,
    "train.log_every": AT_LEAST_1,
    "episodes": AT_LEAST_1,
    # the learners (both SAC variants)
    "algo.batch_size": AT_LEAST_1,
    "algo.buffer_size": AT_LEAST_1,
    "algo.gamma": Range(0.0, 1.0, high_open=True),
    "algo.target_ema": Range(0.0, 1.0, low_open=True),
    "algo.lr_actor": POSITIVE,
    "algo.lr_critic": POSITIVE,
    "algo.lr_encoder": POSITIVE,
    "algo.lr_decoder": POSITIVE,
    "algo.lr_alpha": NON_NEGATIVE,
    "algo.init_alpha": POSITIVE,
    "algo.target_entropy_ratio": Range(0.0, 1.0, low_open=True),
    "algo.hidden_units": AT_LEAST_1,
    "algo.hidden_layers": AT_LEAST_1,
    "algo.feature_dim": AT_LEAST_1,
    "algo.random_steps": NON_NEGATIVE,
    "algo.learning_starts": AT_LEAST_1,
    "algo.updates_per_step": POSITIVE,
    "algo.n_step": AT_LEAST_1,
    "algo.reward_scale": POSITIVE,
    "algo.demo_fraction": Range(0.0, 1.0, high_open=True),
    "algo.bc_weight": NON_NEGATIVE,
    "algo.aux_weight": NON_NEGATIVE,
    "algo.focal_tau": NON_NEGATIVE,
    "algo.pretrain_ae_steps": NON_NEGATIVE,
    "algo.policy_every": AT_LEAST_1,
    "algo.forward_bias": FRACTION,
    # the env and its parts
    "env.action_interval": POSITIVE,
    "env.max_steps": AT_LEAST_1,
    "env.start_min_px": NON_NEGATIVE,
    "env.start_max_px": NON_NEGATIVE,
    "obs.image_size": Range(16.0),
    "obs.frames": AT_LEAST_1,
    "obs.tip_marker_px": NON_NEGATIVE,
    "obs.future_mm": POSITIVE,
    "action.translation_speed": POSITIVE,
    "action.rotation_slow": POSITIVE,
    "action.rotation_fast": POSITIVE,
    "action.max_translation": POSITIVE,
    "action.max_rotation": POSITIVE,
    "env.force_threshold": POSITIVE,
    "phantom.plate_width_mm": POSITIVE,
    "env.target_radius_px": POSITIVE,
    # the reward terms' constants (checked whether reward.terms lists the term or not)
    "reward.sparse.bonus": NON_NEGATIVE,
    "reward.dense.wrong_branch": NON_NEGATIVE,
    "reward.dense.refund": NON_NEGATIVE,
    "reward.dense.out_of_model": NON_NEGATIVE,
    "reward.safe.penalty": NON_NEGATIVE,
    "reward.path_following.goal_radius_cm": NON_NEGATIVE,
    "reward.path_following.progress_clip_cm": POSITIVE,
    # the simulated wire
    "backend.wire.link_length": POSITIVE,
    "backend.wire.tip_link_length": POSITIVE,
    "backend.wire.wire_radius": POSITIVE,
    "backend.wire.tip_links": AT_LEAST_1,
    "backend.wire.substeps": AT_LEAST_1,
    "backend.wire.solver_iterations": AT_LEAST_1,
    "backend.wire.friction": NON_NEGATIVE,
    "backend.wire.link_mass": POSITIVE,
    "backend.wire.distal_length": NON_NEGATIVE,
    "backend.wire.distal_position_gain": Range(0.0, 1.0, low_open=True),
    "backend.wire.bend_position_gain": Range(0.0, 1.0, low_open=True),
    "backend.wire.wall_thickness": POSITIVE,
    "backend.wire.contact_erp": Range(0.0, 1.0, low_open=True),
    "backend.wire.max_refinements": NON_NEGATIVE,
    "backend.wire.wall_limit_mm": NON_NEGATIVE,
    "eval.video_episodes": NON_NEGATIVE,
    "backend.wire.torsional_rigidity": POSITIVE,
    "backend.wire.torsion_friction": NON_NEGATIVE,
    "backend.wire.torsion_kinetic_ratio": Range(0.0, 1.0, low_open=True),
    # evaluation
    "eval.episodes": AT_LEAST_1,
    "eval.max_steps": NON_NEGATIVE,
    "eval.targets_per_anatomy": AT_LEAST_1,
}


def unknown_loggers(names: list[str]) -> str | None:
    """What is wrong with ``logger=names`` (unknown names, with the choices), or None."""
    unknown = [n for n in names if n not in LOGGERS]
    if not unknown:
        return None
    return (
        f"logger={list(names)}: unknown logger(s) {', '.join(map(str, unknown))}; choose from "
        f"{', '.join(LOGGERS)}, e.g. logger=[csv,tensorboard]"
    )


def _one_of(words: tuple[str, ...]) -> str:
    return ", ".join(words[:-1]) + f" or {words[-1]}" if len(words) > 1 else words[0]


def _lookup(cfg: object, dotted: str) -> object:
    node = cfg
    for part in dotted.split("."):
        if not hasattr(node, part):
            return None
        node = getattr(node, part)
    return node


def cannot_learn(cfg: object) -> str | None:
    """What makes a fresh training run go to its end, exit 0 and never learn (checked when
    it starts, not when an old run's config is reloaded), or None."""
    a, t = cfg.algo, cfg.train
    if a.buffer_size < a.batch_size:
        return (
            f"algo.buffer_size={a.buffer_size} is below algo.batch_size={a.batch_size}: the "
            "replay buffer can never hold one batch; raise algo.buffer_size or lower "
            "algo.batch_size"
        )
    if a.learning_starts >= t.total_steps:
        return (
            f"algo.learning_starts={a.learning_starts} is not below train.total_steps="
            f"{t.total_steps}: the run would end before its first update; lower "
            "algo.learning_starts or raise train.total_steps"
        )
    return None


def plate_problem(cfg: object, overrides: list[str]) -> str | None:
    """A ``phantom=`` (or ``phantom.name=``) given for a backend whose plate is its
    calibration's (a real robot), naming another plate than the calibration's: the run would
    be labelled with a plate it never saw."""
    backend = getattr(cfg, "backend", None)
    plate = backend.calibrated_plate() if backend is not None else None
    given = [o for o in overrides if o.lstrip("+~").split("=")[0] in ("phantom", "phantom.name")]
    if plate is None or not given or cfg.phantom.name == plate:
        return None
    return (
        f"{given[0]} contradicts backend.calibration={backend.calibration}, which was made on "
        f"plate '{plate}': a robot's plate is its calibration's, so leave phantom= out (or "
        "calibrate that plate: `vasctk robot calibrate ... calibrate.plate=<name>`)"
    )


def training_problems(cfg: object, resume: bool = False) -> list[str]:
    """What stops ``cfg`` from training, each naming its keys and the fix (beyond
    [`validate`][vasctk.config.validate.validate]'s ranges and choices): an algorithm that does not
    fit the observation or action, options that act on demonstrations never given, and (for a fresh
    run; a resumed one goes on as it was) a setup that would never learn. Checked while composing,
    before a run directory is written (``vasctk.config.refuse``), and again by the trainer for
    configs built in Python."""
    problems = []
    t, a = cfg.train, cfg.algo
    misfit = a.fit_problem(cfg.obs.kind, cfg.action.kind)
    if misfit:
        problems.append(misfit)
    if (a.demo_fraction > 0 or a.bc_weight > 0) and not t.prefill:
        problems.append(
            "algo.demo_fraction and algo.bc_weight act on demonstrations: give them with "
            "train.prefill=<recording> (e.g. from `vasctk record policy=expert`)"
        )
    if a.bc_trains_the_encoder() and (a.bc_weight <= 0 or cfg.obs.kind != "image"):
        problems.append(
            "algo.bc_trains_encoder=true sends behaviour cloning into the pixel encoder: it "
            "needs algo.bc_weight > 0 and obs=image"
        )
    never = None if resume else cannot_learn(cfg)
    if never:
        problems.append(never)
    return problems


def validate(cfg: object) -> object:
    """Raise [`ConfigError`][vasctk.config.validate.ConfigError] naming every key outside its range;
    return ``cfg``."""
    bad = []
    for key, rule in RULES.items():
        value = _lookup(cfg, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        if not rule.allows(float(value)):
            bad.append(f"{key}={value} is out of range: it must be {rule}")
    for key, allowed in CHOICES.items():
        value = _lookup(cfg, key)
        if value is not None and value not in allowed:
            bad.append(f"{key}={value!r} is unknown: use {_one_of(allowed)}")
    env = getattr(cfg, "env", None)
    if env is not None and getattr(env, "start_min_px", 0) > getattr(env, "start_max_px", 0):
        bad.append(
            f"env.start_min_px={env.start_min_px} is above env.start_max_px={env.start_max_px}"
        )
    reward = getattr(cfg, "reward", None)
    if reward is not None:
        try:
            reward.chosen()
        except ValueError as e:
            bad.append(str(e))
    logger_problem = unknown_loggers(list(getattr(cfg, "logger", None) or []))
    if logger_problem:
        bad.append(logger_problem)
    if bad:
        raise ConfigError("invalid config: " + "; ".join(bad))
    return cfg
