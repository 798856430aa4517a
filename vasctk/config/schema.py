"""Schemas of every config group. Each YAML under ``conf/`` starts from one of these, so an
unknown key or a wrong type fails when the config is composed, naming the key."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from omegaconf import MISSING

from .. import DEFAULT_MAX_STEPS
from .backends import BackendOptions, MujocoWireParams, WireParams
from .fields import (
    AT_LEAST_1,
    FRACTION,
    NON_NEGATIVE,
    OPEN_FRACTION,
    POSITIVE,
    Range,
    choices,
    ranged,
)
from .rewards import RewardConfig


@choices
@dataclass
class PhantomConfig:
    """``name``: a built-in (fig1, fig8, straight), a generated anatomy (proc<seed>), a
    whole anatomy set (set:train, set:val, set:test: a new anatomy each episode) or
    ``mask``."""

    name: str = "fig1"
    target: int = 0
    # name=set:*: random | cycle over (anatomy, target) pairs
    set_order: Literal["cycle", "random"] = "random"
    set_targets: int = 5  # name=set:*: targets used per anatomy (at most)
    depth: float = 3.0
    # name=mask: a PNG of white vessels on black, with outset and targets in pixels
    mask_path: str = ""
    outset_px: list[float] = field(default_factory=list)
    # [[col,row], ...]; Any: OmegaConf refuses ints in a nested list[list[float]]
    targets_px: list[Any] = field(default_factory=list)
    plate_width_mm: float = ranged(150.0, POSITIVE)
    # name=proc<seed>: generator knobs
    n_bifurcations: int = 4
    tortuosity: float = 0.5
    radius_min: float = 1.5
    radius_max: float = 2.5


@dataclass
class PyBulletBackendConfig(BackendOptions):
    name: str = "pybullet"
    wire: WireParams = field(default_factory=WireParams)

    def simulated_wire(self) -> WireParams:
        return self.wire


@dataclass
class MujocoBackendConfig(BackendOptions):
    """``backend=mujoco``: the wire as a chain of elastic hinges in MuJoCo."""

    name: str = "mujoco"
    wire: MujocoWireParams = field(default_factory=MujocoWireParams)

    def simulated_wire(self) -> MujocoWireParams:
        return self.wire

    def unsafe_force(self) -> float:
        # MuJoCo's robot pushes until it stalls (4 mN): the expert reads up to 1.0 mN deep in
        # fig1 (friction along the whole wire), a jammed tip the stall (docs/physics.md)
        return 2e-3


@choices
@dataclass
class ReplayBackendConfig(BackendOptions):
    """``backend=replay``: serve a recording (``vasctk record ...``) through the env."""

    name: str = "replay"
    path: str = ""
    # sequential | shuffle (seeded by the episode seed)
    order: Literal["sequential", "shuffle"] = "sequential"
    # follow: ignore the agent, report agreement | strict: end
    on_mismatch: Literal["follow", "strict"] = "follow"


@choices
@dataclass
class ObsConfig:
    """``kind``: image (2 × size × size binary vessel and wire) or state (path features)."""

    kind: Literal["image", "state"] = "image"
    image_size: int = ranged(140, Range(16.0))
    # image options that make the fork decision visible (not the paper's, which is 1 and 0):
    # image: wire channels of this step and the frames − 1 before it; state: this step's
    # feature vector and the frames − 1 before it, concatenated
    frames: int = ranged(1, AT_LEAST_1)
    # a line this long drawn from the tip along its heading
    tip_marker_px: int = ranged(0, NON_NEGATIVE)
    future_mm: float = ranged(5.0, POSITIVE)  # 'future' look-ahead of the path-following state
    # obs=state: true adds the signed heading error, path turn ahead and heading change (15
    # features) to the thesis's 12 unsigned ones (false, the default)
    signed_features: bool = False


@choices
@dataclass
class ActionConfig:
    """``kind``: discrete (the paper's 10 actions) or continuous (translation, rotation)."""

    kind: Literal["discrete", "continuous"] = "discrete"
    translation_speed: float = ranged(4.0, POSITIVE)  # mm/s, forward or backward (discrete)
    rotation_slow: float = ranged(20.0, POSITIVE)  # deg/s (discrete)
    rotation_fast: float = ranged(60.0, POSITIVE)  # deg/s (discrete)
    max_translation: float = ranged(3.0, POSITIVE)  # mm per action (continuous; thesis: 0.3 cm)
    max_rotation: float = ranged(0.3, POSITIVE)  # rad per action (continuous; thesis: 0.3 rad)


@dataclass
class EnvConfig:
    action_interval: float = ranged(0.5, POSITIVE)  # s, as in the paper
    max_steps: int = ranged(DEFAULT_MAX_STEPS, AT_LEAST_1)  # the Gymnasium spec's limit too
    # episode start: tip 10-15 px past the outset (paper)
    start_min_px: float = ranged(10.0, NON_NEGATIVE)
    start_max_px: float = ranged(15.0, NON_NEGATIVE)
    # the task: success is the tip within this radius of the target (paper: 5 px); a
    # robot-wire force above the threshold is unsafe (N), which the safe reward term, the
    # safety metrics and end_on_unsafe read. None: the backend's calibration, between what
    # wall contact reads and what a jammed tip reads in it (BackendOptions.unsafe_force:
    # 7e-4 N for PyBullet and a real robot, 2e-3 N for MuJoCo)
    target_radius_px: float = ranged(5.0, POSITIVE)
    force_threshold: float | None = ranged(None, POSITIVE)
    # End the episode when the force exceeds env.force_threshold (what a real robot's
    # current limit does). The paper only penalises (-200 per step), so the default is off.
    end_on_unsafe: bool = False


@choices
@dataclass
class StabilityOptions:
    """What both SAC variants add to their papers, each off at its paper value (README,
    "Learning that works")."""

    # Stability options (not in the papers; each off at its paper value, see README):
    n_step: int = ranged(1, AT_LEAST_1)  # k-step TD targets (1: the paper's Eq. 1)
    reward_scale: float = ranged(1.0, POSITIVE)  # the critic learns Q of scale · r
    critic_loss: Literal["mse", "huber"] = "mse"  # mse (the paper's) | huber
    normalize_obs: bool = False  # obs=state: running mean/std normaliser of the features
    # train.prefill=<recording>: > 0 keeps the demonstrations in their own buffer, this share of
    # every batch; 0 puts them in the replay buffer, where new experience flushes them
    demo_fraction: float = ranged(0.0, Range(0.0, 1.0, high_open=True))
    # behaviour cloning on the demonstrations, added to J(π)
    bc_weight: float = ranged(0.0, NON_NEGATIVE)


@choices
@dataclass
class LearnerOptions(StabilityOptions):
    """How the learner computes, not what: results agree with fp32 within bf16 rounding."""

    # bf16: the pixel encoder and decoder run in bfloat16 under autocast (fp32 weights and
    # losses); 2.1x the fp32 update at Table I on a CPU with AMX. auto: bf16 where the
    # device has bfloat16 matrix units (AMX, a bf16 GPU), else fp32. fp32 for results that
    # must match bit for bit across machines.
    precision: Literal["fp32", "bf16", "auto"] = "auto"

    # What only some algorithms have, asked of every one (each answers for itself), so the
    # trainer needs no getattr with a default.
    def reconstruction(self) -> str:
        """The auxiliary loss on the encoder's features (``algo.aux_loss``): none here."""
        return "none"

    def ae_pretraining_steps(self) -> int:
        """Auto-encoder updates on prefilled frames before training: none here."""
        return 0

    def bc_trains_the_encoder(self) -> bool:
        """Whether behaviour cloning also trains the pixel encoder: not here."""
        return False

    def random_forward_bias(self) -> float:
        """P(a random action's translation is forced forward): uniform here."""
        return 0.0


@choices
@dataclass
class DiscreteSACConfig(LearnerOptions):
    """``algo=dsac_ae`` / ``algo=sac_discrete``. Defaults are Table I of the DSAC-AE paper."""

    name: Literal["dsac_ae", "sac_discrete"] = "dsac_ae"
    # focal (Eq. 8) | ce (binary cross-entropy) | none (sac_discrete)
    aux_loss: Literal["focal", "ce", "none"] = "focal"
    focal_tau: float = ranged(2.0, NON_NEGATIVE)
    # weight of the reconstruction loss next to J(Q) on the encoder
    aux_weight: float = ranged(1.0, NON_NEGATIVE)
    feature_dim: int = ranged(50, AT_LEAST_1)
    batch_size: int = ranged(512, AT_LEAST_1)
    buffer_size: int = ranged(10_000, AT_LEAST_1)
    lr_critic: float = ranged(1e-4, POSITIVE)
    lr_actor: float = ranged(3e-5, POSITIVE)
    lr_encoder: float = ranged(1e-3, POSITIVE)
    lr_decoder: float = ranged(1e-3, POSITIVE)
    lr_alpha: float = ranged(1e-4, NON_NEGATIVE)  # not in Table I: the critic's rate
    hidden_units: int = ranged(512, AT_LEAST_1)
    hidden_layers: int = ranged(2, AT_LEAST_1)
    # the pixel encoder's stride-2 convolutions, each one's output channels (its first takes
    # the observation's: 2, or 1 + obs.frames), and the decoder's transposed convolutions,
    # each one's input channels (its last gives the observation's): Table I's 4 layers
    conv_channels: list[int] = field(default_factory=lambda: [16, 32, 64, 64])
    deconv_channels: list[int] = field(default_factory=lambda: [64, 64, 32, 16])
    gamma: float = ranged(0.99, Range(0.0, 1.0, high_open=True))
    init_alpha: float = ranged(1.0, POSITIVE)
    # as printed in Table I; the CPU presets use 5e-3
    target_ema: float = ranged(3e-5, OPEN_FRACTION)
    target_entropy_ratio: float = ranged(0.98, OPEN_FRACTION)  # H̄ = ratio · ln|A|
    random_steps: int = ranged(2000, NON_NEGATIVE)  # uniform random actions first (paper Sec. 3.1)
    learning_starts: int = ranged(512, AT_LEAST_1)  # updates begin once the buffer holds this many
    updates_per_step: float = ranged(1.0, POSITIVE)
    # auto-encoder updates on prefilled frames before training
    pretrain_ae_steps: int = ranged(0, NON_NEGATIVE)
    # behaviour cloning also trains the encoder (with the critic's optimiser), as the
    # reconstruction loss does; false keeps SAC-AE's rule that only J(Q) and Eq. 8 reach it
    bc_trains_encoder: bool = False

    def reconstruction(self) -> str:
        return self.aux_loss

    def ae_pretraining_steps(self) -> int:
        return self.pretrain_ae_steps

    def bc_trains_the_encoder(self) -> bool:
        return self.bc_trains_encoder


@choices
@dataclass
class ContinuousSACConfig(LearnerOptions):
    """``algo=sac``: the thesis's SAC (Table 3.5), CleanRL defaults elsewhere."""

    name: Literal["sac"] = "sac"
    feature_dim: int = ranged(50, AT_LEAST_1)
    batch_size: int = ranged(256, AT_LEAST_1)
    buffer_size: int = ranged(100_000, AT_LEAST_1)
    lr_actor: float = ranged(3e-4, POSITIVE)
    lr_critic: float = ranged(1e-3, POSITIVE)
    lr_encoder: float = ranged(1e-3, POSITIVE)
    lr_alpha: float = ranged(1e-3, NON_NEGATIVE)
    hidden_units: int = ranged(256, AT_LEAST_1)
    hidden_layers: int = ranged(2, AT_LEAST_1)
    conv_channels: list[int] = field(default_factory=lambda: [16, 32, 64, 64])
    gamma: float = ranged(0.99, Range(0.0, 1.0, high_open=True))
    target_ema: float = ranged(0.005, OPEN_FRACTION)  # Polyak τ
    init_alpha: float = ranged(0.2, POSITIVE)
    target_entropy: float | None = None  # None: −dim(A)
    policy_every: int = ranged(2, AT_LEAST_1)
    random_steps: int = ranged(5000, NON_NEGATIVE)
    learning_starts: int = ranged(5000, AT_LEAST_1)
    # random phase: P(translation forced forward) (thesis Sec. 3.7)
    forward_bias: float = ranged(0.5, FRACTION)
    updates_per_step: float = ranged(1.0, POSITIVE)

    def random_forward_bias(self) -> float:
        return self.forward_bias


@choices
@dataclass
class TrainConfig:
    """The training runtime. ``mode``: async (actor and learner processes, paper Sec. 2.3),
    sync (collect, then update; for debugging) or ray (actors on a Ray cluster)."""

    total_steps: int = ranged(50_000, AT_LEAST_1)
    mode: Literal["async", "sync", "ray"] = "async"
    num_collectors: int = ranged(1, AT_LEAST_1)
    sync_every: int = ranged(50, AT_LEAST_1)  # env steps between weight copies learner → actor
    # What computes the actor's forward pass: onnxruntime (half torch's time for one image
    # on one thread; its ONNX Runtime session is rebuilt at each weight copy), torch, or auto
    # (onnxruntime for image observations where it is installed, the `export` extra)
    actor_runtime: Literal["auto", "torch", "onnxruntime"] = "auto"
    # torch CPU threads of the learner; 0: cores − local actors
    learner_threads: int = ranged(0, NON_NEGATIVE)
    # reuse: freed tensors' memory serves the next ones instead of going back to the OS
    # (about 2x faster updates on CPU, more resident memory; train/host_memory.py) | release
    host_memory: Literal["reuse", "release"] = "reuse"
    eval_every: int = ranged(5000, NON_NEGATIVE)  # env steps; 0 = never
    eval_episodes: int = ranged(10, AT_LEAST_1)
    checkpoint_every: int = ranged(10_000, NON_NEGATIVE)  # env steps; 0 = only last and best
    log_every: int = ranged(500, AT_LEAST_1)  # env steps between metric rows
    # memmap (on disk, under the run dir) | memory
    buffer_storage: Literal["memmap", "memory"] = "memmap"
    # resume= reads checkpoints/replay back only if it verifies against the digests in
    # last.pt; false resumes with an empty buffer instead (the way out of a damaged one)
    resume_buffer: bool = True
    # the replay buffer stays in checkpoints/replay when the run ends, so resume= can go on
    # with it (a 5k-step image run's is ~170 MB); false deletes it once the run completes
    # (not after Ctrl-C), and a later resume= starts with an empty buffer
    keep_buffer: bool = True
    tensorboard: bool = False  # the older switch: same as adding tensorboard to `logger`
    progress: bool = True
    ray_address: str = ""  # "" = start a local Ray instance
    # recorded transitions into the replay buffer first: a recording folder, or expert:<N>
    # (N episodes of the scripted expert, recorded into the run's demonstrations/ once)
    prefill: str = ""


@choices
@dataclass
class EvalConfig:
    """Evaluation protocol (``vasctk eval``; periodic evaluation in training uses its code).

    ``paper``: the run's phantom and target, ``episodes`` episodes from the paper's
    randomised start (Li et al. Sec. 3). ``split``: every anatomy of each set in ``splits``,
    up to ``targets_per_anatomy`` targets each, ``episodes`` runs per target, episode limit
    ``max_steps`` (thesis Sec. 3.8: 5 targets × 5 runs, limit 1000). With
    ``select_checkpoint`` every saved checkpoint is scored on ``val`` (success, then
    progress) and the best one is reported on the other splits. ``anatomies`` names the
    sets a split draws from: ``thesis`` (train / val / test: Y-fork trees) or ``mixed``
    (mixed_train / mixed_val / mixed_test: four kinds, certified reachable).
    """

    name: Literal["paper", "split"] = "paper"
    episodes: int = ranged(20, AT_LEAST_1)
    stochastic: bool = False  # sample the policy instead of argmax / mean action
    seed: int = 10_000  # seed of the first episode; episode i uses seed + i
    max_steps: int = ranged(0, NON_NEGATIVE)  # 0: the run's env.max_steps
    splits: list[str] = field(default_factory=lambda: ["train", "val", "test"])
    anatomies: Literal["thesis", "mixed"] = "thesis"  # thesis | mixed: which sets the splits are
    targets_per_anatomy: int = ranged(5, AT_LEAST_1)
    select_checkpoint: bool = False
    checkpoint: str = "best"  # best, last or step_<N> (when not selecting)
    # with video=true: the first this many episodes; 0: every one
    video_episodes: int = ranged(3, NON_NEGATIVE)
    # webm (VP9: plays in browsers) | mp4 (mp4v) | gif
    video_format: Literal["webm", "mp4", "gif"] = field(
        default="webm", metadata={"hint": "use webm (VP9: plays in browsers), mp4 or gif"}
    )


@choices
@dataclass
class Config:
    """The experiment: what a run is (and saves in ``config.yaml``). Each command's own
    arguments (``run=``, ``video=``, ``out=``, ...) extend it in
    [`vasctk.config.commands`][vasctk.config.commands], so none of them is saved with a run."""

    phantom: PhantomConfig = MISSING
    backend: Any = MISSING
    obs: ObsConfig = MISSING
    action: ActionConfig = MISSING
    reward: RewardConfig = MISSING
    algo: Any = MISSING
    eval: EvalConfig = MISSING
    env: EnvConfig = field(default_factory=EnvConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    budget_note: str = ""  # set by config group `budget`; printed at the top of reports
    # experiment trackers beside metrics.parquet: any of csv, tensorboard, wandb, mlflow
    # (vasctk/train/loggers.py), e.g. logger=[csv,wandb]; W&B project / MLflow experiment name
    logger: list[Literal["csv", "tensorboard", "wandb", "mlflow"]] = field(
        default_factory=list, metadata={"hint": "e.g. logger=[csv,tensorboard]"}
    )
    logger_project: str = "vasctk"
    seed: int = 0
    device: str = "auto"
