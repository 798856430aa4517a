"""The distributed parts of the runtime: actor weight sync, Ray actors, Hydra sweeps, and
the learner's host memory."""

import subprocess
import sys

import pandas as pd
import pytest
import torch
from tensordict import TensorDict

from vasctk.algos import make_agent
from vasctk.config.compose import compose
from vasctk.config.validate import ConfigError
from vasctk.env.make import make_env
from vasctk.evaluation.policies import sample_observations
from vasctk.runs import checkpoint as ckpt
from vasctk.train.collectors import make_collector
from vasctk.train.policy import make_collector_policy
from vasctk.train.trainer import TrainingError, spaces

from .conftest import slow, vasctk

SMOKE = ["experiment=smoke_train", "train.eval_every=0"]


@pytest.mark.parametrize("runtime", ["torch", "onnxruntime"])
def test_async_actor_process_takes_the_learners_weights(runtime):
    # onnxruntime: the actor process rebuilds its ONNX Runtime session from the weights it is sent
    cfg = compose([*SMOKE, "train.mode=async", "train.sync_every=20"])
    shape, n = spaces(make_env(cfg), cfg)
    agent = make_agent(cfg.algo, shape, n, torch.device("cpu"))
    policy = make_collector_policy(agent, len(shape), random_steps=0, runtime=runtime)
    collector = make_collector(cfg, policy, frames=200)
    actions = []
    try:
        for i, batch in enumerate(collector):
            actions.append(batch["action"].argmax(-1))
            if i == 1:  # the learner now prefers action 3 overwhelmingly
                with torch.no_grad():
                    agent.actor.policy[-1].bias.fill_(-100.0)
                    agent.actor.policy[-1].bias[3] = 100.0
                policy.module.actor.load_state_dict(agent.actor.state_dict())
                collector.update_policy_weights_(TensorDict.from_module(policy))
    finally:
        collector.shutdown()
    assert len(set(torch.cat(actions[:2]).tolist())) > 3  # before: sampling a fresh policy
    # after: the actor process acts with the new weights (one batch may still be in flight)
    assert (torch.cat(actions[4:]) == 3).all()


ACTORS = {
    "dsac_ae, 140 px images": [],
    "sac_discrete, path features": ["experiment=fig1_state"],
    "sac, path features": ["experiment=fig1_continuous"],
}


def _two_policies(overrides: list[str]):
    cfg = compose(overrides)
    shape, n = spaces(make_env(cfg), cfg)
    agent = make_agent(cfg.algo, shape, n, torch.device("cpu"))
    obs = torch.as_tensor(sample_observations(cfg, 24, policy="random"))
    pair = [
        make_collector_policy(agent, len(shape), 0, runtime=r) for r in ("torch", "onnxruntime")
    ]
    return agent, obs, pair


def _actions(policy, obs: torch.Tensor) -> torch.Tensor:
    torch.manual_seed(0)  # the same Gumbel or Gaussian noise for both
    return torch.stack([policy(TensorDict({"observation": o}, []))["action"] for o in obs])


@pytest.mark.parametrize("overrides", ACTORS.values(), ids=ACTORS.keys())
def test_the_onnx_runtime_actor_acts_as_the_torch_actor_on_real_observations(overrides):
    _, obs, (in_torch, in_ort) = _two_policies(overrides)
    got, expected = _actions(in_ort, obs), _actions(in_torch, obs)
    if got.dtype == torch.int64:  # one-hot samples of π: the same for every observation
        assert torch.equal(got, expected)
    else:  # tanh-Gaussian samples: fp32 rounding apart
        assert torch.allclose(got, expected, atol=1e-5)
    fast = in_ort.module._fast
    assert fast is not None and in_ort.module.runtime == "onnxruntime"
    with torch.no_grad():
        x = obs.float()
        if in_ort.module.n_actions is not None:
            assert torch.allclose(fast(x), in_torch.module.actor(x), atol=1e-4)
        else:
            for a, b in zip(fast(x), in_torch.module.actor.dist_params(
                    in_torch.module.actor.encoder(x)), strict=True):  # fmt: skip
                assert torch.allclose(a, b, atol=1e-5)


def test_the_onnx_runtime_actor_rebuilds_when_the_learners_weights_are_loaded():
    agent, obs, (_, in_ort) = _two_policies(ACTORS["dsac_ae, 140 px images"])
    actor = in_ort.module.actor
    _actions(in_ort, obs[:2])  # the ONNX Runtime session is built from the first weights
    version = int(actor.weights_version)
    torch.manual_seed(1)  # every weight differs, not only the policy head's bias
    learner = make_agent(agent.cfg, tuple(obs.shape[1:]), agent.n_actions, torch.device("cpu"))
    with torch.no_grad():  # and the learner now prefers action 7 overwhelmingly
        learner.actor.policy[-1].bias.fill_(-100.0)
        learner.actor.policy[-1].bias[7] = 100.0
    actor.load_state_dict(learner.actor.state_dict())  # what the trainer does each sync
    assert int(actor.weights_version) == version + 1
    assert (_actions(in_ort, obs).argmax(-1) == 7).all()
    with torch.no_grad():
        learner.actor.policy[-1].bias.zero_()  # logits that depend on every weight
        actor.load_state_dict(learner.actor.state_dict())
        _actions(in_ort, obs[:1])
        x = obs.float()
        assert torch.allclose(in_ort.module._fast(x), learner.actor(x), atol=1e-5)


def test_an_unknown_actor_runtime_is_refused_with_the_choices():
    with pytest.raises(ConfigError, match=r"train.actor_runtime=.tensorrt.*auto, torch"):
        compose([*SMOKE, "train.actor_runtime=tensorrt"])


def test_ray_actors_on_a_local_ray_instance(tmp_path):
    run_dir = tmp_path / "ray"
    res = vasctk("train", *SMOKE, "train.mode=ray", "train.total_steps=300",
                 f"hydra.run.dir={run_dir}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    df = pd.read_parquet(run_dir / "metrics.parquet")
    train = df[df.phase == "train"]
    assert train.step.max() == 300
    assert train[train.metric == "critic"].value.notna().all()
    # Ray names an actor's log lines by its repr: not the collector's 76-line one
    assert "env=TransformedEnv(" not in res.stdout + res.stderr


def test_a_local_ray_instance_without_token_authentication_is_refused(tmp_path, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    cfg = compose([*SMOKE, "train.mode=ray"])
    from vasctk.train.collectors import local_ray_instance

    with pytest.raises(TrainingError, match=r"RAY_AUTH_MODE=disabled.*every network interface"):
        local_ray_instance(cfg.train)
    monkeypatch.delenv("RAY_AUTH_MODE")
    init = local_ray_instance(cfg.train)
    assert init["_node_ip_address"] == "127.0.0.1" and init["include_dashboard"] is False


def test_submitit_local_sweep_runs_every_job(tmp_path):
    sweep = tmp_path / "sweep"
    res = vasctk(
        "train", "-m", "hydra/launcher=submitit_local", *SMOKE, "seed=0,1",
        "train.mode=sync", "train.total_steps=250", f"hydra.sweep.dir={sweep}",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    seeds = set()
    for job in ("0", "1"):
        df = pd.read_parquet(sweep / job / "metrics.parquet")
        assert df[df.phase == "train"].step.max() == 250
        seeds.add(int(df.seed.iloc[0]))
    assert seeds == {0, 1}


def test_joblib_sweep_runs_jobs_side_by_side_each_on_its_share_of_the_cores(tmp_path):
    # the default async mode: each job's actor process is started from inside a joblib
    # worker (it failed there with loky's start method)
    sweep = tmp_path / "sweep"
    res = vasctk(
        "train", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", *SMOKE, "seed=0,1",
        "train.total_steps=250", f"hydra.sweep.dir={sweep}",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    for job in ("0", "1"):
        df = pd.read_parquet(sweep / job / "metrics.parquet")
        assert df[df.phase == "train"].step.max() == 250
        assert "2 parallel jobs on" in (sweep / job / "cli.log").read_text()


def test_a_signalled_joblib_sweep_stops_its_workers_each_saving_its_run(tmp_path):
    # signalled, the parent used to die alone and leave its loky workers training on
    import signal
    import subprocess
    import sys
    import time

    import psutil

    sweep = tmp_path / "sweep"
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "vasctk.cli", "train", "-m", "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2", *SMOKE, "seed=0,1", "train.mode=sync",
            "train.total_steps=100000", "train.checkpoint_every=0", f"hydra.sweep.dir={sweep}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    deadline = time.time() + slow(240)
    metrics = [sweep / job / "metrics.parquet" for job in ("0", "1")]
    while not all(m.exists() for m in metrics) and time.time() < deadline:
        time.sleep(0.5)
    assert all(m.exists() for m in metrics), "the two jobs did not start"
    workers = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=slow(240))
    assert proc.returncode == 143, err[-3000:]
    _, alive = psutil.wait_procs(workers, timeout=slow(30))
    assert not alive, [w.cmdline() for w in alive]
    for job in ("0", "1"):
        blob = ckpt.read(sweep / job / "checkpoints" / "last.pt")
        assert 0 < blob["progress"]["env_steps"] < 100000
        assert "vasctk train resume=" in (sweep / job / "cli.log").read_text()


def test_a_killed_trainers_actor_process_ends_with_it(tmp_path):
    # SIGKILL leaves the learner no time to stop its actor: the kernel's parent-death signal
    # does (before, the actor ran on stepping its simulator for 1-4 s)
    import signal
    import subprocess
    import sys
    import time

    import psutil

    run_dir = tmp_path / "killed"
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "vasctk.cli", "train", *SMOKE, "train.mode=async",
            "train.total_steps=100000", "algo.random_steps=100000",
            "algo.learning_starts=99999", "train.progress=false", f"hydra.run.dir={run_dir}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.time() + slow(120)
    while not (run_dir / "metrics.parquet").exists() and time.time() < deadline:
        time.sleep(0.2)  # the first rows: the actor is collecting
    actors = [
        c for c in psutil.Process(proc.pid).children() if "spawn_main" in " ".join(c.cmdline())
    ]
    assert actors and (run_dir / "metrics.parquet").exists()
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=slow(10))
    deadline = time.time() + slow(0.5)
    while any(_running(a) for a in actors) and time.time() < deadline:
        time.sleep(0.05)
    assert not any(_running(a) for a in actors), "an actor outlived its trainer"


def _running(p) -> bool:
    import psutil

    try:
        return p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


HOLD_AND_FREE = """
import sys, torch
from vasctk.train.host_memory import set_host_memory

def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20

changed = set_host_memory(sys.argv[1])
before = rss_mb()
x = torch.ones(200 * 2**20 // 4)  # 200 MB, written
held = rss_mb() - before
del x
print(changed, held, rss_mb() - before)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
@pytest.mark.parametrize("mode", ["reuse", "release"])
def test_host_memory_reuse_keeps_a_freed_tensors_pages_for_the_next(mode):
    """train.host_memory=reuse: a freed 200 MB tensor's pages stay with the process (the next
    activation reuses them instead of faulting in fresh zeroed pages); release gives them
    back to the system at once. Each mode in its own process: the setting is global."""
    out = subprocess.run(
        [sys.executable, "-c", HOLD_AND_FREE, mode], capture_output=True, text=True, check=True
    ).stdout.split()
    changed, held, after_free = out[0] == "True", float(out[1]), float(out[2])
    assert held > 150
    assert changed == (mode == "reuse")
    if mode == "reuse":
        assert after_free > 150
    else:
        assert after_free < 50
