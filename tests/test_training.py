"""Real training runs through the `vasctk` CLI, as subprocesses, on small configs."""

import dataclasses
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import torch
import yaml

from vasctk.config.schema import Config
from vasctk.env.make import make_env
from vasctk.runs import checkpoint as ckpt
from vasctk.runs.artifacts import load_agent

from .conftest import ctrl_c_delivered, slow, vasctk

SMOKE = ["experiment=smoke_train"]


def last_eval(run_dir) -> pd.Series:
    df = pd.read_parquet(run_dir / "metrics.parquet")
    ev = df[df.phase == "eval"]
    return ev[ev.step == ev.step.max()].set_index("metric").value


def test_dsac_ae_learns_to_reach_the_target(dsac_run):
    ev = last_eval(dsac_run)
    assert ev["success_rate"] >= 2 / 3
    # it learned to insert: a fresh network puts about half its mass on forward actions
    agent, cfg = load_agent(dsac_run, "last")
    env = make_env(cfg)
    obs, _ = env.reset(seed=1)
    forward_mass = []
    for _ in range(10):
        logits = agent.actor(torch.as_tensor(obs).unsqueeze(0))
        forward_mass.append(float(logits.detach().softmax(-1)[0, :5].sum()))
        res = env.step(int(logits.argmax()))
        obs = res.observation
        if res.terminated or res.truncated:
            break
    assert np.mean(forward_mass) > 0.7


def test_run_directory_holds_config_checkpoints_and_tidy_metrics(dsac_run):
    assert (dsac_run / "config.yaml").is_file()
    # the experiment, none of the command's arguments (resume=, ...)
    saved = yaml.safe_load((dsac_run / "config.yaml").read_text())
    assert set(saved) == {f.name for f in dataclasses.fields(Config)}
    assert (dsac_run / ".hydra" / "config.yaml").is_file()
    ck = dsac_run / "checkpoints"
    assert {"last.pt", "best.pt", "step_00000300.pt", "step_00000600.pt"} <= {
        p.name for p in ck.iterdir()
    }
    assert (ck / "replay").is_dir()
    assert not (dsac_run / "buffer").exists()  # the memmap working copy is cleaned up
    assert any((dsac_run / "tensorboard").glob("events.out.tfevents.*"))
    df = pd.read_parquet(dsac_run / "metrics.parquet")
    assert list(df.columns[:5]) == ["step", "wall_time", "phase", "metric", "value"]
    assert set(df.phase) == {"train", "eval", "episode"}
    tags = df.iloc[0]
    assert (tags.algo, tags.aux_loss, tags.reward, tags.phantom, tags.seed) == (
        "dsac_ae",
        "focal",
        "full",
        "straight",
        0,
    )
    train = df[df.phase == "train"]
    assert {"critic", "reconstruction", "policy", "alpha", "steps_per_s"} <= set(train.metric)
    assert train.step.max() == 600


def test_resume_continues_with_step_counts_intact(dsac_run):
    before = ckpt.read(dsac_run / "checkpoints" / "last.pt")["progress"]
    res = vasctk("train", f"resume={dsac_run}", "train.total_steps=700", "train.mode=sync")
    assert res.returncode == 0, res.stderr[-3000:]
    after = ckpt.read(dsac_run / "checkpoints" / "last.pt")["progress"]
    assert before["env_steps"] == 600 and after["env_steps"] == 700
    assert after["updates"] == before["updates"] + 100
    df = pd.read_parquet(dsac_run / "metrics.parquet")
    assert df[df.phase == "train"].step.max() == 700
    assert df[df.phase == "train"].wall_time.is_monotonic_increasing


def test_sac_continuous_learns_on_state_features(tmp_path):
    run_dir = tmp_path / "sac"
    res = vasctk(
        "train",
        "phantom=straight",
        "algo=sac",
        "action=continuous",
        # the stiff-shaft wire: on the graded one (2026-12-15) this 1k-step run ends with a
        # policy that retracts at this start; open in the issue on wire physics
        "backend.wire.distal_length=0",
        "obs=state",
        "train.mode=sync",
        "algo.random_steps=300",
        "algo.learning_starts=300",
        "algo.batch_size=128",
        "train.total_steps=1000",
        "train.eval_every=500",
        "train.eval_episodes=3",
        "env.max_steps=60",
        "train.progress=false",
        f"hydra.run.dir={run_dir}",
    )
    assert res.returncode == 0, res.stderr[-3000:]
    assert last_eval(run_dir)["success_rate"] >= 2 / 3
    agent, cfg = load_agent(run_dir, "last")
    obs, _ = make_env(cfg).reset(seed=3)
    assert float(agent.act(torch.as_tensor(obs).unsqueeze(0))[0, 0]) > 0.5  # inserts


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["algo=dsac_ae", "obs=state"], "use obs=image"),
        (["action=continuous"], "chooses among the 10 discrete actions: use action=discrete"),
        (["resume=/nonexistent/run"], "no checkpoints/last.pt"),
        (["train.mode=warp"], "train.mode='warp' is unknown: use async, sync or ray"),
        (["train.host_memory=keep"], "train.host_memory='keep' is unknown: use reuse"),
        (["algo.bc_weight=1"], "train.prefill=<recording>"),
        (
            ["algo.demo_fraction=1.0", "train.prefill=somewhere"],
            "algo.demo_fraction=1.0 is out of range",
        ),
        (["-m", "action=discrete,continuous"], "the sweep's job action=continuous"),
    ],
)
def test_bad_training_input_fails_while_composing_and_writes_nothing(args, message, tmp_path):
    out = tmp_path / "never-written"
    res = vasctk("train", *args, *SMOKE, f"hydra.run.dir={out}", f"hydra.sweep.dir={out}")
    assert res.returncode == 2
    assert message in res.stderr + res.stdout
    assert "Traceback" not in res.stderr + res.stdout
    assert not out.exists()


def test_resume_of_a_directory_that_is_no_run_creates_nothing(tmp_path):
    typo = tmp_path / "outputs" / "2026-12-12" / "10-00-0O"
    res = vasctk("train", f"resume={typo}")
    assert res.returncode == 2 and "no checkpoints/last.pt" in res.stderr + res.stdout
    assert not typo.exists() and not typo.parent.exists()


def test_existing_run_directory_is_refused(dsac_run):
    res = vasctk("train", *SMOKE, f"hydra.run.dir={dsac_run}")
    assert res.returncode == 2
    assert "already holds a run" in res.stderr + res.stdout
    assert "resume=" in res.stderr + res.stdout


def test_two_runs_started_in_one_directory_do_not_mix(tmp_path):
    # what two `vasctk train` started in the same second (one timestamped directory) did:
    # one crashed on the other's buffer and the folder mixed their configs and metrics
    run_dir = tmp_path / "same"
    cmd = [sys.executable, "-m", "vasctk.cli", "train", *SMOKE, "train.mode=sync",
           "train.total_steps=200", "algo.learning_starts=100", "train.eval_every=0",
           f"hydra.run.dir={run_dir}"]  # fmt: skip
    procs = [subprocess.Popen([*cmd, f"seed={seed}"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True) for seed in (0, 1)]  # fmt: skip
    outs = [p.communicate(timeout=slow(600))[0] for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, 2], outs
    refused = outs[[p.returncode for p in procs].index(2)]
    assert "already holds a run" in refused and "resume=" in refused
    assert (run_dir / "checkpoints" / "last.pt").is_file()
    winner = [p.returncode for p in procs].index(0)  # its seed is its index
    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    assert set(metrics.seed) == {winner}
    assert f"seed: {winner}" in (run_dir / "config.yaml").read_text()


@pytest.mark.parametrize(
    ("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl_c", "sigterm"]
)
def test_ctrl_c_saves_a_checkpoint_and_exits_cleanly(tmp_path, sig, status):
    # SIGTERM is what SLURM sends on pre-emption or at the time limit
    run_dir = tmp_path / "interrupted"
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "vasctk.cli", "train", *SMOKE, "train.mode=sync",
            "train.total_steps=100000", "train.eval_every=0", "train.checkpoint_every=0",
            f"hydra.run.dir={run_dir}",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=ctrl_c_delivered,
    )  # fmt: skip
    deadline = time.time() + slow(120)
    # metrics are flushed at every train log: once the file exists, training is underway
    while not (run_dir / "metrics.parquet").exists() and time.time() < deadline:
        time.sleep(0.5)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=slow(120))
    assert proc.returncode == status, err[-3000:]
    assert "resume=" in out + err
    blob = ckpt.read(run_dir / "checkpoints" / "last.pt")
    assert 0 < blob["progress"]["env_steps"] < 100000


def test_resume_after_sigkill_logs_each_step_once(tmp_path):
    # killed between checkpoints, a run has logged steps past its last.pt; resumed, it runs
    # them again: their first rows are set aside, not kept twice (nor deleted)
    run_dir = tmp_path / "killed"
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "vasctk.cli", "train", *SMOKE, "train.mode=sync",
            "train.total_steps=100000", "train.eval_every=0", "train.checkpoint_every=100",
            "train.log_every=25", "algo.random_steps=100000", "algo.learning_starts=99999",
            f"hydra.run.dir={run_dir}",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline, last = time.time() + slow(180), run_dir / "checkpoints" / "last.pt"
    try:
        while time.time() < deadline:
            if last.exists() and (run_dir / "metrics.parquet").exists():
                logged = pd.read_parquet(run_dir / "metrics.parquet").step.max()
                saved = ckpt.read(last)["progress"]["env_steps"]
                if logged > saved:
                    break
            time.sleep(0.2)
    finally:
        proc.kill()
        proc.wait(timeout=slow(60))
    saved = ckpt.read(last)["progress"]["env_steps"]
    logged = pd.read_parquet(run_dir / "metrics.parquet").step.max()
    res = vasctk("train", f"resume={run_dir}", f"train.total_steps={saved + 50}")
    assert res.returncode == 0, res.stderr[-3000:]
    df = pd.read_parquet(run_dir / "metrics.parquet")
    train = df[df.phase == "train"]
    assert not train.duplicated(["step", "metric"]).any()
    assert train.step.max() == saved + 50
    if logged > saved:
        aside = pd.read_parquet(run_dir / "metrics_after_checkpoint.parquet")
        assert aside.step.min() > saved


def test_train_says_what_it_trains_and_where_at_start_without_dependency_chatter(tmp_path):
    run_dir = tmp_path / "said"
    res = vasctk(
        "train", *SMOKE, "train.mode=sync", "train.total_steps=50", "algo.random_steps=50",
        "algo.learning_starts=40", "train.eval_every=0", f"hydra.run.dir={run_dir}",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    first = next(line for line in (res.stdout + res.stderr).splitlines() if "[vasctk" in line)
    assert "train dsac_ae (focal) on straight" in first and str(run_dir) in first
    assert "Initialized" not in res.stdout + res.stderr  # TorchRL's storage INFO lines


def test_a_bare_train_says_it_runs_the_papers_table_i_settings_and_names_the_short_run(
    tmp_path,
):
    """No experiment= or budget=: the paper's settings, days on a CPU; the warning comes
    before training starts (the run here is made small by hand, which keeps it bare)."""
    bare = vasctk(
        "train", "phantom=straight", "obs.image_size=48", "algo.batch_size=8",
        "train.total_steps=50", "algo.random_steps=50", "algo.learning_starts=40",
        "train.eval_every=0", "device=cpu", f"hydra.run.dir={tmp_path / 'bare'}",
    )  # fmt: skip
    assert bare.returncode == 0, bare.stderr[-3000:]
    said = bare.stdout + bare.stderr
    assert "the paper's Table I settings" in said and "experiment=quickstart" in said
    preset = vasctk(
        "train", *SMOKE, "train.mode=sync", "train.total_steps=50", "algo.random_steps=50",
        "algo.learning_starts=40", "train.eval_every=0", f"hydra.run.dir={tmp_path / 'set'}",
    )  # fmt: skip
    assert preset.returncode == 0 and "Table I" not in preset.stdout + preset.stderr


def test_the_replay_buffer_is_kept_with_its_size_said_or_dropped_at_the_end(tmp_path):
    short = [*SMOKE, "train.mode=sync", "train.total_steps=50", "algo.random_steps=50",
             "algo.learning_starts=40", "train.eval_every=0"]  # fmt: skip
    kept = vasctk("train", *short, f"hydra.run.dir={tmp_path / 'kept'}")
    assert kept.returncode == 0, kept.stderr[-3000:]
    assert (tmp_path / "kept" / "checkpoints" / "replay").is_dir()
    said = kept.stdout + kept.stderr
    assert "replay buffer kept for resume=" in said and " MB " in said
    run = tmp_path / "dropped"
    dropped = vasctk("train", *short, "train.keep_buffer=false", f"hydra.run.dir={run}")
    assert dropped.returncode == 0, dropped.stderr[-3000:]
    assert not (run / "checkpoints" / "replay").exists()
    assert (run / "checkpoints" / "last.pt").is_file()
    resumed = vasctk("train", f"resume={run}", "train.total_steps=100")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    said = resumed.stdout + resumed.stderr
    assert "has no replay buffer" in said and "resuming with an empty one" in said


def test_the_algo_option_list_offers_algorithms_not_schemas(tmp_path):
    res = vasctk("train", "algo=foo", f"hydra.run.dir={tmp_path / 'run'}")
    out = res.stdout + res.stderr
    assert res.returncode != 0 and "Could not find 'algo/foo'" in out
    options = out.split("Available options in 'algo':")[1].split("Config search path")[0]
    assert options.split() == ["dsac_ae", "sac", "sac_discrete"]
    assert not (tmp_path / "run").exists()


def test_setups_that_cannot_learn_are_refused_before_anything_is_written(tmp_path):
    cases = (
        (["algo.buffer_size=32", "algo.batch_size=64"],
         "algo.buffer_size=32 is below algo.batch_size=64"),
        (["train.total_steps=150"], "algo.learning_starts=200 is not below train.total_steps=150"),
    )  # fmt: skip
    for i, (args, says) in enumerate(cases):
        run_dir = tmp_path / f"run{i}"
        res = vasctk("train", *SMOKE, "train.mode=sync", *args, f"hydra.run.dir={run_dir}")
        out = res.stdout + res.stderr
        assert res.returncode == 2 and says in out and "Traceback" not in out, out[-2000:]
        assert not run_dir.exists()


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory):
    """A short sync run that ended with its replay buffer saved, for the resume checks."""
    run = tmp_path_factory.mktemp("stopped") / "run"
    res = vasctk(
        "train", *SMOKE, "train.mode=sync", "train.total_steps=150", "algo.learning_starts=64",
        "train.eval_every=0", f"hydra.run.dir={run}",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    return run


def test_a_damaged_replay_buffer_is_refused_on_resume_with_the_way_out(stopped_run, tmp_path):
    import shutil

    replay = stopped_run / "checkpoints" / "replay"
    assert replay.is_dir() and not (stopped_run / "checkpoints" / "replay.tmp").exists()
    damaged = tmp_path / "damaged"
    shutil.copytree(stopped_run, damaged)
    memmap = max(
        (damaged / "checkpoints" / "replay").rglob("*.memmap"), key=lambda p: p.stat().st_size
    )
    memmap.write_bytes(memmap.read_bytes()[: memmap.stat().st_size // 2])  # truncated
    res = vasctk("train", f"resume={damaged}", "train.total_steps=200")
    out = res.stdout + res.stderr
    assert res.returncode == 2 and "does not match the digests" in out, out[-2000:]
    assert memmap.name in out and "train.resume_buffer=false" in out and "Traceback" not in out
    res = vasctk("train", f"resume={damaged}", "train.total_steps=200", "train.resume_buffer=false")
    out = res.stdout + res.stderr
    assert res.returncode == 0 and "resuming with an empty replay buffer" in out, out[-2000:]


def test_a_pickle_in_a_replay_buffer_is_never_read(stopped_run, tmp_path):
    import pickle
    import shutil

    run = tmp_path / "run"
    shutil.copytree(stopped_run, run)
    replay = run / "checkpoints" / "replay"
    assert not (replay / "prefetch.pkl").exists()  # vasctk keeps none
    proof = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (shutil.copyfile, (str(run / "config.yaml"), str(proof)))

    (replay / "prefetch.pkl").write_bytes(pickle.dumps(Payload()))
    res = vasctk("train", f"resume={run}", "train.total_steps=200")
    out = res.stdout + res.stderr
    assert res.returncode == 2 and "prefetch.pkl is a pickle" in out, out[-2000:]
    assert not proof.exists()  # the crafted file did not run
