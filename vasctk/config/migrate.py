"""Configs saved by earlier vasctk versions, read by this one: a renamed key must not cost
anyone a run (``vasctk eval run=``, ``report`` and ``resume=`` reload saved configs).

Until 2026-12-18 the reward was one flat node: four switches (``reward.sparse: true``, ...)
and its terms' constants side by side (``reward.sparse_bonus``, ``reward.pf_goal``), with
the task's target radius and force threshold in it too; and the root held the commands'
arguments (``run``, ``video``, ``rollout.*``, ...) beside the experiment, ``prefill`` too.
Until 2026-12-24 the pixel networks' channels were ``algo.encoder_channels`` and
``algo.decoder_channels``, each with the observation's channels at one end (replaced by what
the observation had); ``algo.conv_channels`` and ``algo.deconv_channels`` leave them out.
"""

from __future__ import annotations

from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf

# the old switches, in the order the old reward summed its terms
SWITCHES = ("sparse", "dense", "safe", "path_following")

RENAMED = {
    "reward.sparse_bonus": "reward.sparse.bonus",
    "reward.wrong_branch": "reward.dense.wrong_branch",
    "reward.wrong_branch_refund": "reward.dense.refund",
    "reward.out_of_model": "reward.dense.out_of_model",
    "reward.safe_penalty": "reward.safe.penalty",
    "reward.pf_goal": "reward.path_following.goal",
    "reward.pf_progress_gain": "reward.path_following.progress_gain",
    "reward.pf_deviation_gain": "reward.path_following.deviation_gain",
    "reward.pf_bend_gain": "reward.path_following.bend_gain",
    "reward.pf_step_penalty": "reward.path_following.step_penalty",
    "reward.pf_scale": "reward.path_following.scale",
    "reward.target_radius_px": "env.target_radius_px",
    "reward.force_threshold": "env.force_threshold",
    "prefill": "train.prefill",
}
# the commands' arguments, saved with runs before they had nodes of their own: not the run's
COMMAND_KEYS = (
    "run", "policy", "video", "episodes", "out", "resume", "rollout", "emulator", "calibrate",
)  # fmt: skip


# old key → (new key, the entry the new one leaves out: the observation's channels)
CHANNELS = {
    "encoder_channels": ("conv_channels", slice(1, None)),
    "decoder_channels": ("deconv_channels", slice(None, -1)),
}


def _channels(node: DictConfig) -> None:
    algo = node.get("algo")
    if not isinstance(algo, DictConfig):
        return
    for old, (new, kept) in CHANNELS.items():
        if old in algo:
            algo[new] = list(algo.pop(old))[kept]


def _old_reward(node: DictConfig) -> bool:
    reward = node.get("reward")
    return isinstance(reward, DictConfig) and any(isinstance(reward.get(k), bool) for k in SWITCHES)


def migrate_saved(node: DictConfig) -> DictConfig:
    """A saved ``config.yaml`` in today's keys (changed in place and returned)."""
    for key in COMMAND_KEYS:
        node.pop(key, None)
    if "prefill" in node:
        OmegaConf.update(node, "train.prefill", node.pop("prefill"), merge=True, force_add=True)
    _channels(node)
    if not _old_reward(node):
        return node
    reward = node.reward
    terms = [k for k in SWITCHES if reward.get(k, False) is True]
    for k in SWITCHES:
        reward.pop(k, None)
    for old, new in RENAMED.items():
        leaf = old.removeprefix("reward.")
        if old.startswith("reward.") and leaf in reward:
            value = reward.pop(leaf)
            OmegaConf.update(node, new, value, merge=True, force_add=True)
    reward.terms = terms
    return node


def migrate_overrides(overrides: list[str]) -> tuple[list[str], dict[str, bool]]:
    """Saved command-line overrides in today's keys, and the old reward switches among them
    (``reward.safe=True``), which [`apply_switches`][vasctk.config.migrate.apply_switches] turns
    into ``reward.terms``."""
    out, switches = [], {}
    for o in overrides:
        key, eq, value = o.partition("=")
        bare = key.lstrip("+~")
        if eq and bare.startswith("reward.") and bare.split(".", 1)[1] in SWITCHES:
            switches[bare.split(".", 1)[1]] = value.strip().lower() == "true"
            continue
        if bare.split(".", 1)[0] in COMMAND_KEYS:
            continue
        if eq and bare in RENAMED:
            o = key[: len(key) - len(bare)] + RENAMED[bare] + "=" + value
        old = bare.removeprefix("algo.")
        if eq and bare.startswith("algo.") and old in CHANNELS:
            new, kept = CHANNELS[old]
            parsed = OverridesParser.create().parse_override(o).value()
            if not isinstance(parsed, list):
                raise ValueError(f"saved override {o}: a list of channels was expected")
            entries = parsed[kept]
            o = f"{key[: len(key) - len(bare)]}algo.{new}=[{','.join(map(str, entries))}]"
        out.append(o)
    return out, switches


def apply_switches(node: DictConfig, switches: dict[str, bool]) -> None:
    """``reward.terms`` as the old switches left it: the composed terms, each switch added or
    removed, in the old summing order."""
    if not switches:
        return
    on = {t for t in node.reward.terms if switches.get(t, True)}
    on |= {t for t, v in switches.items() if v}
    node.reward.terms = [t for t in SWITCHES if t in on]
