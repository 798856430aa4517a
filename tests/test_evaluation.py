"""Evaluation: metrics on scripted policies with known outcomes, protocols, selection, CLI."""

import pandas as pd
import pytest

from vasctk.config.compose import compose
from vasctk.env.make import make_env
from vasctk.evaluation.episodes import run_episode
from vasctk.evaluation.policies import scripted
from vasctk.evaluation.protocols import cases, select_checkpoint

from .conftest import vasctk

STRAIGHT = ["phantom=straight", "env.max_steps=60"]


def test_forward_succeeds_on_the_straight_phantom_with_exact_metrics():
    cfg = compose(STRAIGHT)
    env = make_env(cfg)
    rec = run_episode(env, scripted("forward", True), seed=1)
    assert rec.success and rec.terminated and not rec.truncated
    assert rec.progress == 1.0
    assert rec.wrong_branch_entries == 0 and rec.safety_violations == 0
    assert rec.reward_per_step == pytest.approx(rec.total_reward / rec.steps)
    # +400 at the target plus the dense reward: the decrease in distance to the target
    assert 400 + 25 < rec.total_reward < 400 + 40
    # the tip travels about the remaining path: 48 mm minus the 11-16 mm start, minus 5 px
    assert 20 < rec.tip_path_length < 35
    # 4 mm/s for 0.5 s per action
    assert rec.steps == pytest.approx(rec.tip_path_length / 2.0, abs=2)


def test_backward_fails_with_no_progress():
    env = make_env(compose(STRAIGHT))
    rec = run_episode(env, scripted("backward", True), seed=1)
    assert not rec.success and rec.terminated  # retracted out of the model
    assert rec.progress == pytest.approx(0.0, abs=0.02)
    assert rec.total_reward < -50  # the out-of-model penalty


def test_split_protocol_covers_disjoint_anatomy_sets():
    cfg = compose(["eval=split", "eval.targets_per_anatomy=2", "eval.episodes=3"])
    cs = cases(cfg)
    by_split = {s: {c.phantom for c in cs if c.split == s} for s in ("train", "val", "test")}
    assert len(by_split["train"]) == 4 and len(by_split["val"]) == 2
    assert len(by_split["test"]) == 5
    assert not by_split["test"] & (by_split["train"] | by_split["val"])
    assert all(len(c.seeds) == 3 and c.target < 2 for c in cs)
    assert cfg.eval.max_steps == 1000


def test_checkpoint_selection_picks_the_best_on_validation():
    cfg = compose([*STRAIGHT, "eval.episodes=2"])
    policies = {"step_a": "backward", "step_b": "forward", "step_c": "random"}
    best, table = select_checkpoint(
        cfg, list(policies), lambda name: scripted(policies[name], True), progress=False
    )
    assert best == "step_b"
    assert table.set_index("checkpoint").loc["step_b", "val_success"] == 1.0


def test_eval_cli_on_a_trained_run_writes_tables(dsac_run):
    res = vasctk("eval", f"run={dsac_run}", "eval.episodes=4")
    assert res.returncode == 0, res.stderr[-3000:]
    out = dsac_run / "eval" / "paper-best-episodes4"  # named by what the command changed
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert len(episodes) == 4 and set(episodes.checkpoint) == {"best"}
    assert episodes.success.mean() >= 0.5
    assert pd.read_csv(out / "episodes.csv").shape == episodes.shape
    summary = pd.read_csv(out / "summary.csv")
    assert {"success", "progress", "steps", "reward_per_step", "bend_energy"} <= set(summary.metric)
    assert "| paper | 4 |" in (out / "summary.md").read_text()
    # held-out episodes go beside it, not over it
    res = vasctk("eval", f"run={dsac_run}", "eval.episodes=2", "eval.seed=20000")
    assert res.returncode == 0, res.stderr[-3000:]
    held_out = pd.read_parquet(
        dsac_run / "eval" / "paper-best-episodes2-seed20000" / "episodes.parquet"
    )
    assert len(held_out) == 2 and len(pd.read_parquet(out / "episodes.parquet")) == 4


def test_a_run_trained_on_pybullet_evaluates_on_mujoco_as_a_named_transfer(dsac_run):
    res = vasctk("eval", f"run={dsac_run}", "eval.episodes=2", "backend=mujoco")
    assert res.returncode == 0, res.stderr[-3000:]
    out = dsac_run / "eval" / "transfer-pybullet-to-mujoco-paper-best-episodes2-backendmujoco"
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert len(episodes) == 2 and set(episodes.backend) == {"mujoco"}
    assert (
        "trained on backend=pybullet, evaluated on backend=mujoco"
        in (out / "summary.md").read_text()
    )


def test_eval_cli_split_protocol_with_checkpoint_selection(dsac_run):
    res = vasctk(
        "eval", f"run={dsac_run}", "eval=split", "eval.episodes=1", "eval.targets_per_anatomy=1",
        "eval.max_steps=15", "eval.splits=[val,test]",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    outs = list((dsac_run / "eval").glob("split-step_*"))
    assert len(outs) == 1
    selection = pd.read_csv(outs[0] / "selection.csv")
    assert set(selection.checkpoint) >= {"step_00000300", "step_00000600"}
    episodes = pd.read_parquet(outs[0] / "episodes.parquet")
    assert set(episodes.split) == {"val", "test"} and len(episodes) == 7


def _evaluations(run_dir) -> list[str]:
    folder = run_dir / "eval"
    return sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []


def test_eval_of_a_run_refuses_an_override_that_would_change_the_run(dsac_run):
    before = _evaluations(dsac_run)
    res = vasctk("eval", f"run={dsac_run}", "eval.episodes=1", "reward=sparse")
    out = res.stdout + res.stderr
    assert res.returncode == 2 and "reward=sparse would change the run" in out, out[-2000:]
    assert "Traceback" not in out
    assert _evaluations(dsac_run) == before  # nothing written
    # an override that agrees with the run's own config (as the robot path passes its
    # serial settings to train and eval alike) is no change: the evaluation runs
    from vasctk.api import evaluate

    assert len(evaluate(dsac_run, ["eval.episodes=1", "phantom=straight"])) == 1


def test_a_run_on_a_plate_it_never_saw_is_a_named_transfer_beside_the_baselines(tmp_path, dsac_run):
    import cv2

    from vasctk.phantoms.drawn import hairpin

    img, outset, target = hairpin()
    mask = tmp_path / "hairpin.png"
    cv2.imwrite(str(mask), img)
    res = vasctk(
        "eval", f"run={dsac_run}", "phantom=mask", f"phantom.mask_path={mask}",
        f"phantom.outset_px=[{outset[0]},{outset[1]}]",
        f"phantom.targets_px=[[{target[0]},{target[1]}]]", "eval.episodes=2",
        "eval.max_steps=10",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (out,) = (dsac_run / "eval").glob("plate-mask_hairpin-*")
    assert "transfer evaluation" in res.stdout + res.stderr
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert set(episodes.split) == {"plate"} and len(episodes) == 2
    policies = pd.read_csv(out / "policies.csv")
    assert list(policies.policy[1:]) == ["scripted:expert", "scripted:forward", "scripted:random"]
    assert (policies.episodes == 2).all()
    for name in ("expert", "forward", "random"):  # the baselines ran the same seeds
        base = pd.read_parquet(out / "baselines" / name / "episodes.parquet")
        assert list(base.seed) == list(episodes.seed)
    assert "The same episodes, each policy" in (out / "summary.md").read_text()


def test_eval_of_a_checkpoint_outside_a_run_names_the_checkpoint(tmp_path, dsac_run):
    import shutil

    stray = tmp_path / "best.pt"
    shutil.copy(dsac_run / "checkpoints" / "best.pt", stray)
    for run, says in ((stray, "not in a run's checkpoints/ folder"),
                      (tmp_path / "gone.pt", "no such checkpoint file")):  # fmt: skip
        res = vasctk("eval", f"run={run}")
        out = res.stdout + res.stderr
        assert res.returncode == 2 and f"run={run}: " in out and says in out, out[-2000:]
        assert str(tmp_path.parent) + " has no" not in out  # not the grandparent's fault


def test_eval_without_a_policy_says_what_to_give():
    res = vasctk("eval")
    assert res.returncode == 2 and "run=<run dir" in res.stdout + res.stderr


def test_eval_video_has_a_frame_per_step(tmp_path):
    import cv2

    out = tmp_path / "ev"
    res = vasctk("eval", "policy=forward", *STRAIGHT, "eval.episodes=1", "video=true",
                 f"hydra.run.dir={out}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (video,) = (out / "videos").glob("*.webm")  # VP9: browsers play it
    assert video.stem.endswith(("_success", "_fail"))
    cap = cv2.VideoCapture(str(video))
    frames = 0
    ok, frame = cap.read()
    while ok:
        frames += 1
        ok, _ = cap.read()
    steps = int(pd.read_csv(out / "episodes.csv").steps.iloc[0])
    assert frames == steps + 1  # the start and every step
    assert frame.shape == (480, 480, 3)
    # PyBullet's C banner and per-connect "argv[0]=" stay out of the command's output
    assert "pybullet build time" not in res.stdout + res.stderr
    assert "argv[0]=" not in res.stdout + res.stderr


def test_a_scripted_baseline_under_a_seed_sweeping_preset_runs_once(tmp_path):
    # experiment=arch_state sweeps seed=0,1,2,3,4 for training (hydra.mode=MULTIRUN)
    out = tmp_path / "ev"
    res = vasctk("eval", "policy=forward", "experiment=arch_state", "env.max_steps=10",
                 "eval.episodes=1", f"hydra.run.dir={out}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert (res.stdout + res.stderr).count("paper: success") == 1
    assert len(pd.read_csv(out / "episodes.csv")) == 1
    # a sweep asked for on the command line is still one
    sweep = tmp_path / "sweep"
    res = vasctk("eval", "-m", "policy=forward,random", *STRAIGHT, "eval.episodes=1",
                 f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert {p.name for p in sweep.iterdir() if p.is_dir()} >= {"0", "1"}


def test_an_eval_sweep_over_runs_evaluates_every_one(dsac_run, tmp_path):
    # each job composes under the eval command's own node, even after the first job
    # reloaded its run's config (which composes the experiment alone)
    res = vasctk("eval", "-m", f"run={dsac_run},{dsac_run}", "eval.episodes=1",
                 "eval.seed=777", f"hydra.sweep.dir={tmp_path / 'sweep'}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert (res.stdout + res.stderr).count("paper: success") == 2


def test_eval_refuses_a_video_format_it_cannot_write(tmp_path):
    res = vasctk("eval", "policy=forward", *STRAIGHT, "eval.episodes=1", "video=true",
                 "eval.video_format=avi", f"hydra.run.dir={tmp_path / 'ev'}")  # fmt: skip
    assert res.returncode != 0
    assert "eval.video_format='avi': use webm" in res.stdout + res.stderr
    assert not (tmp_path / "ev" / "videos").exists()


@pytest.mark.parametrize("fmt", ["torchscript", "onnx"])
def test_exported_actor_matches_the_original(dsac_run, fmt):
    import json

    res = vasctk("export", f"run={dsac_run}", f"format={fmt}")
    assert res.returncode == 0, res.stderr[-3000:]
    suffix = "pt" if fmt == "torchscript" else "onnx"
    assert (dsac_run / "export" / f"actor_best.{suffix}").is_file()
    result = json.loads((dsac_run / "export" / f"actor_best.{suffix}.json").read_text())
    assert result["format"] == fmt and result["action_agreement"] == 1.0
    assert result["observations_checked"] == 64 and result["latency_ms_exported"] > 0
    out = res.stdout + res.stderr
    # the exporter's own chatter (graph passes, skipped torchvision ops) stays out of the log
    for noise in ("onnx_ir", "onnxscript", "[torch.onnx]", "torchvision", "FutureWarning"):
        assert noise not in out, out[-2000:]


def test_a_checkpoint_of_another_algorithm_is_named_as_such(tmp_path, dsac_run):
    import shutil

    import torch

    from vasctk.algos import make_agent
    from vasctk.runs import checkpoint as ckpt

    run = tmp_path / "run"
    shutil.copytree(dsac_run, run, ignore=shutil.ignore_patterns("replay", "eval"))
    blob = ckpt.read(run / "checkpoints" / "best.pt")
    shape, actions = tuple(blob["meta"]["obs_shape"]), blob["meta"]["action_size"]
    other = make_agent(compose(["algo=sac_discrete"]).algo, shape, actions, torch.device("cpu"))
    meta = {"algo": "sac_discrete", "obs_shape": list(shape), "action_size": actions}
    ckpt.save(run / "checkpoints" / "best.pt", other, ckpt.Progress(), meta)
    res = vasctk("eval", f"run={run}", "eval.episodes=1")
    out = res.stdout + res.stderr
    assert res.returncode == 2 and "was written by algo=sac_discrete" in out, out[-2000:]
    assert "config.yaml says algo=dsac_ae" in out and "Traceback" not in out


def test_a_run_exported_as_a_policy_evaluates_the_same_and_is_small(tmp_path, dsac_run):
    out = tmp_path / "policy"
    res = vasctk("export", f"run={dsac_run}", "format=run", f"out={out}")
    assert res.returncode == 0, res.stderr[-3000:]
    assert sorted(p.name for p in out.iterdir()) == ["checkpoints", "config.yaml", "overrides.yaml"]
    full = (dsac_run / "checkpoints" / "best.pt").stat().st_size
    assert (out / "checkpoints" / "best.pt").stat().st_size < 0.6 * full  # no optimiser state
    runs = []
    for run in (dsac_run, out):
        res = vasctk("eval", f"run={run}", "eval.episodes=2", "eval.seed=30000")
        assert res.returncode == 0, res.stderr[-3000:]
        (folder,) = (run / "eval").glob("paper-best-*seed30000*")
        runs.append(pd.read_parquet(folder / "episodes.parquet"))
    cols = ["seed", "success", "steps", "total_reward"]
    pd.testing.assert_frame_equal(runs[0][cols], runs[1][cols])  # the same policy
    res = vasctk("train", f"resume={out}")
    assert res.returncode == 2 and "no checkpoints/last.pt there" in res.stdout + res.stderr


def test_a_missing_best_checkpoint_is_explained_by_what_the_run_did(tmp_path, dsac_run, caplog):
    import shutil

    from omegaconf import OmegaConf

    from vasctk.runs.artifacts import resolve_checkpoint

    run = tmp_path / "run"
    shutil.copytree(dsac_run, run, ignore=shutil.ignore_patterns("replay", "eval"))
    (run / "checkpoints" / "best.pt").unlink()
    with caplog.at_level("WARNING"):
        assert resolve_checkpoint(run, "best") == "last"
    assert "evaluated during training, so best.pt was deleted" in caplog.text
    saved = OmegaConf.load(run / "config.yaml")
    saved.train.eval_every = 0
    (run / "config.yaml").write_text(OmegaConf.to_yaml(saved))
    caplog.clear()
    with caplog.at_level("WARNING"):
        assert resolve_checkpoint(run, "best") == "last"
    assert "train.eval_every=0: it never evaluated" in caplog.text


def test_only_keys_a_run_really_lacks_are_said_to_postdate_it(tmp_path, dsac_run, caplog):
    """Evaluating a fresh run on another backend brings that backend's own keys: they are
    not keys added to vasctk after the run. A key the saved config lacks is named."""
    import shutil

    from omegaconf import OmegaConf

    from vasctk.runs.artifacts import load_run_config

    with caplog.at_level("INFO"):
        assert load_run_config(dsac_run, ["backend=mujoco"]).backend.name == "mujoco"
    assert "predates" not in caplog.text
    run = tmp_path / "run"
    shutil.copytree(dsac_run, run, ignore=shutil.ignore_patterns("replay", "eval"))
    saved = OmegaConf.load(run / "config.yaml")
    del saved.train["keep_buffer"]
    (run / "config.yaml").write_text(OmegaConf.to_yaml(saved))
    caplog.clear()
    with caplog.at_level("INFO"):
        assert load_run_config(run).train.keep_buffer is True
    assert "config.yaml predates train.keep_buffer: today's defaults used" in caplog.text


def test_commands_whose_results_go_elsewhere_leave_no_run_folder_behind(tmp_path, dsac_run):
    """`phantom list`, `phantom show out=`, `eval run=` write nothing into the working
    directory; a command whose results are its run directory still makes one."""
    here = tmp_path / "here"
    here.mkdir()
    for args in (("phantom", "list"),
                 ("phantom", "show", "phantom=fork", f"out={tmp_path / 'fork.png'}"),
                 ("eval", f"run={dsac_run}", "eval.episodes=1")):  # fmt: skip
        res = vasctk(*args, cwd=here)
        assert res.returncode == 0, res.stderr[-3000:]
        assert list(here.iterdir()) == [], (args, list(here.rglob("*")))
    assert (tmp_path / "fork.png").is_file()
    res = vasctk("phantom", "show", "phantom=fork", cwd=here)
    assert res.returncode == 0, res.stderr[-3000:]
    (png,) = here.glob("outputs/*/*/phantom_fork.png")
    assert (png.parent / "cli.log").is_file()
