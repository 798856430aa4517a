"""Simulator benchmarks: env steps/s (obs=image, obs=state), cost of one observation, and
how much of the tip's heading an image shows."""

from __future__ import annotations

import tempfile
import time
import typing
from pathlib import Path

import numpy as np
import torch

from ..config.compose import compose
from ..env.core import GuidewireEnv
from ..env.make import make_env
from ..env.visibility import heading_visibility
from ..evaluation.episodes import run_episode
from ..evaluation.expert import ExpertPolicy
from ..evaluation.recorder import RecordingEnv, recording_meta
from ..recordings.format import RecordingWriter

if typing.TYPE_CHECKING:
    from ..physics.mujoco_backend import MujocoBackend
    from ..physics.pybullet_backend import PyBulletBackend


def env_steps_per_second(overrides: list[str], steps: int = 300, repeats: int = 3) -> float:
    env = make_env(compose(overrides))
    rng = np.random.default_rng(0)
    rates = []
    for r in range(repeats):
        env.reset(seed=r)
        t0 = time.perf_counter()
        for _ in range(steps):
            res = env.step(int(rng.integers(10)))
            if res.terminated or res.truncated:
                env.reset()
        rates.append(steps / (time.perf_counter() - t0))
    env.close()
    return float(np.median(rates))


def expert_steps_per_second(overrides: list[str], episodes: int = 3) -> float:
    """Env steps/s under the scripted expert on ``phantom=fig1`` with images: the wire goes
    deep, where random actions leave it near the outset (median over episodes)."""
    cfg = compose(["obs=image", *overrides])
    env = make_env(cfg)
    rates = []
    for seed in range(episodes):
        rec = run_episode(env, ExpertPolicy(), seed)
        rates.append(rec.steps / rec.wall_time)
    env.close()
    return float(np.median(rates))


def heading_visibility_px() -> dict[str, float]:
    """Wire pixels that change between tip headings ≥ 20° apart (min and median over pairs),
    with the paper's one-pixel wire and with a tip marker: the table of
    docs/results/learning.md."""
    out = {}
    for phantom, insertion, size, marker in (
        ("fork", 14.0, 64, 0), ("fork", 14.0, 64, 6), ("fig1", 25.0, 64, 0),
        ("fig1", 25.0, 96, 0), ("fig1", 25.0, 96, 8), ("fig1", 25.0, 140, 0),
        ("fig1", 25.0, 140, 8),
    ):  # fmt: skip
        cfg = compose([f"phantom={phantom}", f"obs.image_size={size}",
                       f"obs.tip_marker_px={marker}"])  # fmt: skip
        env = make_env(cfg)
        assert isinstance(env, GuidewireEnv)
        change = heading_visibility(env, insertion).pixel_change(20.0)
        env.close()
        key = f"heading_visibility_{phantom}_{size}px_marker{marker}"
        out[f"{key}_min_px"] = float(change.min())
        out[f"{key}_median_px"] = float(np.median(change))
    return out


def mujoco_profile(steps: int = 300) -> dict[str, float]:
    """Where an image env step on ``backend=mujoco`` spends its time (medians over seeded
    random actions on the default phantom): MuJoCo's steps (summed over the substeps), and
    within them its collision detection and constraint solve (MuJoCo's own timers), against
    the whole env step; the rest is the observation, the tracker and Python around them."""
    import mujoco

    mujoco.set_mjcb_time(time.perf_counter)  # MuJoCo's timers read this clock
    env = make_env(compose(["obs=image", "backend=mujoco"]))
    backend = typing.cast("MujocoBackend", env.backend)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    whole, physics, collision, solve, contacts = [], [], [], [], []
    timer = backend.data.timer
    collide = int(mujoco.mjtTimer.mjTIMER_POS_COLLISION)
    constrain = int(mujoco.mjtTimer.mjTIMER_CONSTRAINT)
    try:
        for _ in range(steps):
            before = [timer[t].duration for t in (collide, constrain)]
            t0 = time.perf_counter()
            res = env.step(int(rng.integers(10)))
            whole.append(time.perf_counter() - t0)
            physics.append(backend.last_physics_seconds)
            collision.append(timer[collide].duration - before[0])
            solve.append(timer[constrain].duration - before[1])
            contacts.append(backend.data.ncon)
            if res.terminated or res.truncated:
                env.reset()
    finally:
        mujoco.set_mjcb_time(None)
        env.close()
    return {
        "mujoco_env_step_ms_median": float(np.median(whole) * 1e3),
        "mujoco_physics_ms_median": float(np.median(physics) * 1e3),
        "mujoco_collision_ms_median": float(np.median(collision) * 1e3),
        "mujoco_constraint_solve_ms_median": float(np.median(solve) * 1e3),
        "mujoco_physics_share_median": float(np.median(np.asarray(physics) / whole)),
        "mujoco_contacts_median": float(np.median(contacts)),
    }


def vector_env_steps_per_second(workers: int, backend: str = "mujoco", steps: int = 300) -> float:
    """Env steps/s of ``workers`` image envs stepped together in as many processes
    (Gymnasium's ``make_vec``, asynchronous; seeded random actions), all workers' steps
    counted: the scaling of one machine's simulations over its cores."""
    import gymnasium as gym

    import vasctk  # noqa: F401 - registers the env id

    envs = gym.make_vec(
        "vasctk/GuidewireNav-v0",
        num_envs=workers,
        vectorization_mode="async",
        backend=backend,
        obs="image",
    )
    envs.reset(seed=0)
    envs.action_space.seed(0)
    for _ in range(10):  # the workers' start-up and first resets, not timed
        envs.step(envs.action_space.sample())
    t0 = time.perf_counter()
    for _ in range(steps):
        envs.step(envs.action_space.sample())
    rate = workers * steps / (time.perf_counter() - t0)
    envs.close()
    return float(rate)


def render_ms(n: int = 2000) -> float:
    env = make_env(compose(["obs=image"]))
    env.reset(seed=0)
    tel, info = env.telemetry, env.step_info
    assert info is not None  # after the reset
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        env.observe(tel, info, np.zeros(2))
        times.append(time.perf_counter() - t0)
    env.close()
    return float(np.median(times) * 1e3)


def rerun_state_cost(steps: int = 200) -> dict[str, float]:
    """What saving each step's start for the reruns (``backend.wire.max_refinements``) costs
    against a step, and what Bullet's own ``saveState`` would cost instead (medians, image
    env on the default phantom, seeded random actions)."""
    env = make_env(compose(["obs=image"]))
    backend = typing.cast("PyBulletBackend", env.backend)
    client = backend.client
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    save, step, bullet = [], [], []
    for i in range(steps):
        t0 = time.perf_counter()
        backend._save_state()
        save.append(time.perf_counter() - t0)
        if i % 20 == 0:  # slow, and each state it keeps holds memory until removed
            t0 = time.perf_counter()
            state = client.saveState()
            bullet.append(time.perf_counter() - t0)
            client.removeState(state)
        t0 = time.perf_counter()
        res = env.step(int(rng.integers(10)))
        step.append(time.perf_counter() - t0)
        if res.terminated or res.truncated:
            env.reset()
    env.close()
    return {
        "rerun_save_state_us_median": float(np.median(save) * 1e6),
        "rerun_env_step_ms_median": float(np.median(step) * 1e3),
        "rerun_save_share_of_step_median": float(np.median(save) / np.median(step)),
        "bullet_save_state_ms_median": float(np.median(bullet) * 1e3),
    }


def recording_overhead(episodes: int = 5) -> dict[str, float]:
    """What recording adds to a step: median per step and the cost at an episode's end."""
    cfg = compose(["obs=image", "env.max_steps=100"])
    with tempfile.TemporaryDirectory() as d:
        env = RecordingEnv(make_env(cfg), RecordingWriter(Path(d), recording_meta(cfg)))
        rng = np.random.default_rng(0)
        step_times, ends = [], []
        for ep in range(episodes):
            env.reset(seed=ep)
            while True:
                t0 = time.perf_counter()
                res = env.step(int(rng.integers(10)))
                step_times.append(time.perf_counter() - t0)
                if res.terminated or res.truncated:
                    ends.append(env.write_seconds[-1])
                    break
        writes = np.asarray(env.write_seconds[: len(step_times)])
        env.close()
    return {
        "record_write_ms_per_step_median": float(np.median(writes) * 1e3),
        "record_write_ms_episode_end_median": float(np.median(ends) * 1e3),
        "record_share_of_step_time_median": float(np.median(writes / np.asarray(step_times))),
    }


def run() -> dict[str, float]:
    torch.set_num_threads(1)
    return {
        "env_steps_per_s_image": env_steps_per_second(["obs=image"]),
        "env_steps_per_s_state": env_steps_per_second(["obs=state"]),
        # what holding the robot at the walls costs (a look-up of every wire point a step,
        # and the reruns where a wall is met), against Bullet's contacts alone, same run
        "env_steps_per_s_image_walls_held": env_steps_per_second(
            ["obs=image", "backend.wire.wall_limit_mm=0.2"]
        ),
        # the all-4 mm shaft of 2026-12-12 to 2026-12-18 against today's graded one, same run
        "env_steps_per_s_image_uniform_shaft": env_steps_per_second(
            ["obs=image", "backend/wire=uniform"]
        ),
        # what 12 substeps and solid walls cost: the settings before them, same run
        "env_steps_per_s_image_8_substeps_mesh_walls": env_steps_per_second(
            ["obs=image", "backend.wire.substeps=8", "backend.wire.walls=mesh"]
        ),
        # torque through the shaft (backend.wire.torsion=elastic) against today's 1:1 roll
        "env_steps_per_s_image_elastic_torsion": env_steps_per_second(
            ["obs=image", "backend.wire.torsion=elastic"]
        ),
        # the angled tip that enters side branches (24 substeps, 4 tip links), same run
        "env_steps_per_s_image_angled_wire": env_steps_per_second(
            ["obs=image", "backend/wire=angled"]
        ),
        # random actions keep the wire near the outset; the expert's episodes go deep into
        # fig1, where more of the wire is in the phantom
        "expert_steps_per_s_image": expert_steps_per_second([]),
        "expert_steps_per_s_image_angled_wire": expert_steps_per_second(["backend/wire=angled"]),
        # the wire in MuJoCo (backend=mujoco), same run: its random and expert steps
        "env_steps_per_s_image_mujoco": env_steps_per_second(["obs=image", "backend=mujoco"]),
        "env_steps_per_s_state_mujoco": env_steps_per_second(["obs=state", "backend=mujoco"]),
        "expert_steps_per_s_image_mujoco": expert_steps_per_second(["backend=mujoco"]),
        **mujoco_profile(),
        # many simulations at once: 1 and 2 worker processes (one per core here)
        "vector_env_steps_per_s_image_mujoco_1_worker": vector_env_steps_per_second(1),
        "vector_env_steps_per_s_image_mujoco_2_workers": vector_env_steps_per_second(2),
        "render_observation_ms": render_ms(),
        **heading_visibility_px(),
        **rerun_state_cost(),
        **recording_overhead(),
    }
