"""Every check of a config, in one place, run once when it is built (the command line,
``compose``, the trainer and ``make_env`` for configs built in Python).

What a single value may be is declared on its field ([`vasctk.config.fields`][vasctk.config.fields]:
``Literal`` choices, ``ranged`` numbers), so that ``algo.batch_size=0``, ``algo.gamma=2`` or
``obs.kind=rgb`` stops at start naming the key and what it may be, rather than training on
NaN losses and exiting 0. What depends on several keys is below, each check naming the keys
and the fix: [`validate`][vasctk.config.validate.validate] (any config),
[`training_problems`][vasctk.config.validate.training_problems] (what stops a run from
training) and [`plate_problem`][vasctk.config.validate.plate_problem] (a robot's plate).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .fields import ConfigError, Range

__all__ = ["ConfigError", "plate_problem", "training_problems", "validate"]

# experiment trackers (vasctk/train/loggers.py); metrics.parquet is written in every case
LOGGERS = ("csv", "tensorboard", "wandb", "mlflow")


def _one_of(words: tuple[str, ...]) -> str:
    return ", ".join(words[:-1]) + f" or {words[-1]}" if len(words) > 1 else words[0]


def field_problems(node: Any, prefix: str = "") -> list[str]:
    """Each field of ``node`` (a config dataclass, walked into its nodes) whose value its
    declaration does not allow: a number out of its ``range``, a word not among its
    ``choices``."""
    bad = []
    for f in dataclasses.fields(node):
        key, value = f"{prefix}{f.name}", getattr(node, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            bad += field_problems(value, f"{key}.")
            continue
        rule: Range | None = f.metadata.get("range")
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if rule is not None and number and not rule.allows(float(value)):
            bad.append(f"{key}={value} is out of range: it must be {rule}")
        words: tuple[str, ...] | None = f.metadata.get("choices")
        if words is None or value is None:
            continue
        hint = f.metadata.get("hint")
        if isinstance(value, list):
            unknown = [str(v) for v in value if v not in words]
            if unknown:
                bad.append(
                    f"{key}={list(value)}: unknown {f.name}(s) {', '.join(unknown)}; choose from "
                    f"{', '.join(words)}" + (f", {hint}" if hint else "")
                )
        elif value not in words and hint:
            bad.append(f"{key}={value!r}: {hint}")
        elif value not in words:
            bad.append(f"{key}={value!r} is unknown: use {_one_of(words)}")
    return bad


def wire_problems(wire: Any) -> list[str]:
    """What a simulated wire's keys (``backend.wire``) cannot be together."""
    if getattr(wire, "proximal_link_length", 0) < 0:
        return [
            f"backend.wire.proximal_link_length={wire.proximal_link_length}: use 0 (the same "
            "as link_length) or a length in mm"
        ]
    return []


def check_wire(wire: Any) -> None:
    """Raise [`ConfigError`][vasctk.config.fields.ConfigError] for what a simulated wire's
    parameters may not hold: for a wire built in code and handed straight to its backend,
    which no composed config checked."""
    bad = field_problems(wire, "backend.wire.") + wire_problems(wire)
    if bad:
        raise ConfigError("; ".join(bad))


def _across_fields(cfg: Any) -> list[str]:
    """What depends on several keys of any config (those it has)."""
    bad = []
    backend = getattr(cfg, "backend", None)
    wire = backend.simulated_wire() if backend is not None else None
    if wire is not None:
        bad += wire_problems(wire)
    env = getattr(cfg, "env", None)
    if env is not None and env.start_min_px > env.start_max_px:
        bad.append(
            f"env.start_min_px={env.start_min_px} is above env.start_max_px={env.start_max_px}"
        )
    reward = getattr(cfg, "reward", None)
    if reward is not None:
        try:
            reward.chosen()
        except ValueError as e:
            bad.append(str(e))
    algo, obs = getattr(cfg, "algo", None), getattr(cfg, "obs", None)
    if algo is not None and obs is not None and obs.kind == "image":
        bad += _pixel_network_problems(algo, obs.image_size)
    return bad


def _pixel_network_problems(algo: Any, image_size: int) -> list[str]:
    """The pixel encoder's stride-2 convolutions must leave an image, and the decoder mirror
    them: ``algo.conv_channels`` (each convolution's output) and ``algo.deconv_channels``
    (each transposed convolution's input; the last one's output is the observation)."""
    bad = []
    convs = list(algo.conv_channels)
    if not convs:
        bad.append("algo.conv_channels=[]: give each convolution's channels, e.g. [16,32,64,64]")
        return bad
    size = image_size
    for _ in convs:
        size = (size - 3) // 2 + 1
    if size < 1:
        bad.append(
            f"obs.image_size={image_size} is too small for {len(convs)} stride-2 "
            "convolutions: use at least 32 px"
        )
    deconvs = getattr(algo, "deconv_channels", None)
    if deconvs is None or algo.reconstruction() == "none":
        return bad
    if len(deconvs) != len(convs):
        bad.append(
            f"algo.deconv_channels={list(deconvs)} needs {len(convs)} entries, one per "
            f"convolution of algo.conv_channels={convs} (its mirror)"
        )
    elif deconvs[0] != convs[-1]:
        bad.append(
            f"algo.deconv_channels must start with the encoder's last channel count "
            f"(algo.conv_channels[-1]={convs[-1]}), got {deconvs[0]}"
        )
    return bad


def algorithm_misfit(algo: Any, obs_kind: str, action_kind: str) -> str | None:
    """Why this algorithm cannot run on these observations and actions (the fix included),
    or None."""
    name = algo.name
    if name == "sac":
        if action_kind != "continuous":
            return "algo=sac outputs continuous commands: use action=continuous"
        return None
    if action_kind != "discrete":
        return f"algo={name} chooses among the 10 discrete actions: use action=discrete"
    if name == "dsac_ae" and algo.aux_loss == "none":
        return (
            "algo=dsac_ae needs a reconstruction loss (algo.aux_loss=focal or ce); "
            "without one it is algo=sac_discrete"
        )
    if name == "sac_discrete" and algo.aux_loss != "none":
        return "algo=sac_discrete has no decoder: leave algo.aux_loss=none"
    if name == "dsac_ae" and obs_kind != "image":
        return (
            "algo=dsac_ae reconstructs the paper's 2-channel images: use obs=image "
            "(for obs=state use algo=sac_discrete, or algo=sac action=continuous)"
        )
    return None


def cannot_learn(cfg: Any) -> str | None:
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


def plate_problem(cfg: Any, overrides: list[str]) -> str | None:
    """A ``phantom=`` (or ``phantom.name=``) given for a backend whose plate is its
    calibration's (a real robot), naming another plate than the calibration's: the run would
    be labelled with a plate it never saw."""
    backend = getattr(cfg, "backend", None)
    plate = backend.calibrated_plate() if backend is not None else None
    given = [o for o in overrides if o.lstrip("+~").split("=")[0] in ("phantom", "phantom.name")]
    if backend is None or plate is None or not given or cfg.phantom.name == plate:
        return None
    return (
        f"{given[0]} contradicts backend.calibration={backend.calibration}, which was made on "
        f"plate '{plate}': a robot's plate is its calibration's, so leave phantom= out (or "
        "calibrate that plate: `vasctk robot calibrate ... calibrate.plate=<name>`)"
    )


def training_problems(cfg: Any, resume: bool = False) -> list[str]:
    """What stops ``cfg`` from training, each naming its keys and the fix (beyond
    [`validate`][vasctk.config.validate.validate]'s ranges and choices): an algorithm that does not
    fit the observation or action, options that act on demonstrations never given, and (for a fresh
    run; a resumed one goes on as it was) a setup that would never learn. Checked while composing,
    before a run directory is written (``vasctk.config.refuse``), and again by the trainer for
    configs built in Python."""
    problems = []
    t, a = cfg.train, cfg.algo
    misfit = algorithm_misfit(a, cfg.obs.kind, cfg.action.kind)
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


def validate(cfg: Any) -> Any:
    """Raise [`ConfigError`][vasctk.config.fields.ConfigError] naming every key whose value its
    field does not allow, and every combination of keys that cannot work; return ``cfg``."""
    bad = field_problems(cfg) + _across_fields(cfg)
    if bad:
        raise ConfigError("invalid config: " + "; ".join(bad))
    return cfg
