"""`vasctk report` on a real multirun made here: tables, plots, html, and missing jobs."""

import shutil

import pandas as pd
import pytest

from .conftest import vasctk


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """2 algorithms × 2 seeds of tiny training runs, one Hydra multirun."""
    sweep_dir = tmp_path_factory.mktemp("report") / "sweep"
    res = vasctk(
        "train", "-m", "experiment=smoke_train", "algo=dsac_ae,sac_discrete", "seed=0,1",
        "train.mode=sync", "train.total_steps=150", "train.eval_every=150",
        "train.checkpoint_every=0", "algo.random_steps=100", "algo.learning_starts=64",
        f"hydra.sweep.dir={sweep_dir}",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    return sweep_dir


def test_report_on_a_sweep_writes_md_html_csv_and_plots(sweep, tmp_path):
    out = tmp_path / "report"
    res = vasctk("report", str(sweep), f"out={out}", "note=tiny CPU budget, not the paper's")
    assert res.returncode == 0, res.stderr[-3000:]
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4
    assert sorted(zip(runs.algo, runs.seed, strict=True)) == [
        ("dsac_ae", 0), ("dsac_ae", 1), ("sac_discrete", 0), ("sac_discrete", 1),
    ]  # fmt: skip
    assert (runs.status == "complete").all() and (runs.last_step == 150).all()
    assert runs.wall_time_s.gt(0).all() and runs.steps_per_s.gt(0).all()
    # a run's rate is its steps over its wall time, not the mean of its interval rates
    assert runs.steps_per_s.tolist() == (runs.last_step / runs.wall_time_s).tolist()
    curves = pd.read_csv(out / "curves.csv")
    reward = curves[curves.metric == "episode_reward"]
    assert set(reward.seeds) == {2} and reward.group.nunique() == 2
    # only the auto-encoder has a reconstruction curve
    assert curves[curves.metric == "reconstruction"].group.str.contains("dsac_ae").all()
    # evaluation success at the evaluation steps themselves, over both seeds
    ev = curves[curves.metric == "eval_success_rate"]
    assert set(ev.step) == {150} and set(ev.seeds) == {2} and ev.group.nunique() == 2
    curves_png = ("eval_success", "eval_progress", "reward", "success", "reconstruction")
    for name in (*curves_png, "reconstructions"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    for name in curves_png:  # vector copies for a paper
        assert (out / f"{name}.pdf").read_bytes()[:4] == b"%PDF"
    md = (out / "report.md").read_text()
    assert "tiny CPU budget" in md and "![Learning curves" in md
    assert "Fig." not in md  # no figure numbers of the papers in the titles
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 6  # self-contained
    assert pd.read_csv(out / "missing.csv").empty


def test_report_gives_held_out_success_with_intervals_and_improvement(sweep, tmp_path):
    runs_dir = tmp_path / "sweep"
    shutil.copytree(sweep, runs_dir)
    for run in sorted(runs_dir.glob("[0-9]*")):
        res = vasctk("eval", f"run={run}", "eval.episodes=2", "eval.seed=20000",
                     f"hydra.run.dir={tmp_path / 'eval' / run.name}")  # fmt: skip
        assert res.returncode == 0, res.stderr[-3000:]
    out = tmp_path / "report"
    res = vasctk("report", str(runs_dir), f"out={out}")
    assert res.returncode == 0, res.stderr[-3000:]
    held = pd.read_csv(out / "held_out_stats.csv")
    assert len(held) == 2 and set(held.seeds) == {2} and set(held.episodes) == {4}
    assert (held.mean_low <= held["mean"]).all() and (held["mean"] <= held.mean_high).all()
    pairs = pd.read_csv(out / "improvement.csv")
    assert len(pairs) == 2 and set(pairs.X) == set(pairs.Y)  # both orders of the two groups
    assert (out / "performance_profile.png").read_bytes()[:4] == b"\x89PNG"
    md = (out / "report.md").read_text()
    assert "Held-out success across seeds" in md and "P(X > Y)" in md


def test_an_archived_report_rebuilds_after_the_runs_are_gone(sweep, tmp_path):
    runs_dir = tmp_path / "sweep"
    shutil.copytree(sweep, runs_dir)
    first = tmp_path / "first"
    res = vasctk("report", str(runs_dir), f"out={first}", "archive=true")
    assert res.returncode == 0, res.stderr[-3000:]
    archived = sorted(p.name for p in (first / "runs").iterdir())
    assert archived == [
        "dsac_ae-focal-full-straight-image-seed0", "dsac_ae-focal-full-straight-image-seed1",
        "sac_discrete-none-full-straight-image-seed0",
        "sac_discrete-none-full-straight-image-seed1",
    ]  # fmt: skip
    # small: no buffer, demonstrations or checkpoints
    sizes = [f.stat().st_size for f in (first / "runs").rglob("*") if f.is_file()]
    assert sum(sizes) < 500_000
    assert not list((first / "runs").rglob("*.pt"))
    shutil.rmtree(runs_dir)
    again = tmp_path / "again"
    res = vasctk("report", str(first / "runs"), f"out={again}")
    assert res.returncode == 0, res.stderr[-3000:]
    cols = ["algo", "seed", "status", "last_step", "final_eval_success"]
    before = pd.read_csv(first / "runs.csv")[cols].sort_values(["algo", "seed"])
    after = pd.read_csv(again / "runs.csv")[cols].sort_values(["algo", "seed"])
    pd.testing.assert_frame_equal(before.reset_index(drop=True), after.reset_index(drop=True))
    pd.testing.assert_frame_equal(
        pd.read_csv(first / "curves.csv"), pd.read_csv(again / "curves.csv")
    )


def test_runs_that_differ_in_a_setting_the_tags_miss_are_reported_apart(sweep, tmp_path):
    """Two seeds of one algorithm, one run at each algo.precision: two groups (their curves
    are not averaged together), labelled and archived by the setting."""
    runs_dir = tmp_path / "sweep"
    shutil.copytree(sweep, runs_dir)
    for job in runs_dir.glob("*/.hydra/overrides.yaml"):
        text = job.read_text()
        if "algo=dsac_ae" in text:
            precision = "bf16" if "seed=0" in text else "fp32"
            job.write_text(text + f"- algo.precision={precision}\n")
    out = tmp_path / "report"
    res = vasctk("report", str(runs_dir), f"out={out}", "archive=true")
    assert res.returncode == 0, res.stderr[-3000:]
    reward = pd.read_csv(out / "curves.csv").query("metric == 'episode_reward'")
    assert reward.group.nunique() == 3 and set(reward.seeds) == {1, 2}
    assert "DSAC-AE (focal), algo.precision=bf16" in (out / "report.md").read_text()
    archived = {p.name for p in (out / "runs").iterdir()}
    assert "dsac_ae-focal-full-straight-image-precision_bf16-seed0" in archived
    assert "sac_discrete-none-full-straight-image-seed1" in archived  # it set no precision


def test_report_refuses_an_archive_option_it_does_not_know(sweep, tmp_path):
    res = vasctk("report", str(sweep), f"out={tmp_path}", "archive=yes")
    assert res.returncode == 2 and "archive=yes: use true or false" in res.stderr


def test_report_lists_a_deleted_job_as_missing(sweep, tmp_path):
    shutil.rmtree(sweep / "3")
    out = tmp_path / "report"
    res = vasctk("report", str(sweep), f"out={out}")
    assert res.returncode == 0, res.stderr[-3000:]
    assert len(pd.read_csv(out / "runs.csv")) == 3
    missing = pd.read_csv(out / "missing.csv")
    assert len(missing) == 1
    assert "algo=sac_discrete" in missing.overrides[0] and "seed=1" in missing.overrides[0]
    assert "sac_discrete" in (out / "report.md").read_text().split("Missing")[-1]


def test_report_on_nothing_fails_clearly(tmp_path):
    res = vasctk("report", str(tmp_path))
    assert res.returncode == 2 and "no vasctk training runs" in res.stdout + res.stderr


TINY = [
    "budget=cpu", "train.total_steps=100", "algo.random_steps=50", "algo.learning_starts=64",
    "train.eval_every=100", "train.eval_episodes=1", "train.checkpoint_every=100",
    "train.mode=sync", "train.progress=false", "hydra.sweeper.params.seed=0",
]  # fmt: skip


def test_paper_preset_is_one_command_ending_in_a_report(tmp_path):
    sweep = tmp_path / "fig7a"
    # short episodes: the two jobs' evaluations were most of this test's minute
    res = vasctk(
        "train", "experiment=paper_fig7a", *TINY, "env.max_steps=60", f"hydra.sweep.dir={sweep}"
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    runs = pd.read_csv(sweep / "report" / "runs.csv")
    assert sorted(runs.aux_loss) == ["ce", "focal"]  # the sweep the preset names
    assert (
        not (sweep / "report" / "missing.csv").is_file()
        or pd.read_csv(sweep / "report" / "missing.csv").empty
    )
    assert "Budget: CPU" in (sweep / "report" / "report.md").read_text()


def test_thesis_preset_selects_on_val_and_reports_test(tmp_path):
    sweep = tmp_path / "thesis"
    res = vasctk(
        "train", "experiment=thesis_split", *TINY, "eval.episodes=1",
        "eval.targets_per_anatomy=1", "eval.max_steps=10", f"hydra.sweep.dir={sweep}",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (evaluation,) = (sweep / "0" / "eval").iterdir()
    assert evaluation.name.startswith("split-step_")
    assert (evaluation / "selection.csv").is_file()
    ev = pd.read_csv(sweep / "report" / "eval.csv")
    assert set(ev.split) == {"train", "val", "test"}
    assert ev.set_index("split").loc["test", "episodes"] == 5  # 5 unseen anatomies
    # the scripted baselines on the same episodes, in the report beside the learner
    base = pd.read_csv(sweep / "report" / "baselines.csv")
    assert set(base.policy) == {"expert", "forward", "random"}
    assert set(base.split) == {"train", "val", "test"}
    assert (base.set_index(["policy", "split"]).episodes.xs("test", level="split") == 5).all()
    assert (base.mean_low <= base["mean"]).all() and (base["mean"] <= base.mean_high).all()
    expert = pd.read_csv(sweep / "baselines" / "expert" / "episodes.csv")
    learner = pd.read_csv(evaluation / "episodes.csv")

    def cases(df):
        return sorted(zip(df.split, df.phantom, df.target, df.seed, strict=True))

    assert cases(expert) == cases(learner)
    assert (
        "Scripted policies on the same held-out episodes"
        in (sweep / "report" / "report.md").read_text()
    )


def test_a_command_line_sweep_narrows_the_presets_sweep(tmp_path):
    """`experiment=paper_fig7b reward=sparse seed=0,1`: 2 jobs expected, not the preset's 9."""
    import yaml

    from vasctk.report.runs import expected_jobs

    multirun = tmp_path / "multirun.yaml"
    multirun.write_text(yaml.safe_dump({"hydra": {
        "overrides": {"task": ["experiment=paper_fig7b", "reward=sparse", "seed=0,1"]},
        "sweeper": {"params": {"algo": "dsac_ae", "reward": "full,dense,sparse",
                               "seed": "0,1,2"}},
    }}))  # fmt: skip
    jobs = expected_jobs(multirun)
    assert sorted((j["reward"], j["seed"]) for j in jobs) == [("sparse", "0"), ("sparse", "1")]


def test_a_job_is_found_whatever_way_hydra_wrote_its_values():
    """Typed `algo.lr_critic=3e-4 train.progress=false`, the job's overrides.yaml says 0.0003
    and False: the job is there, not missing (2026-12-16: all 3 runs of a report were listed
    as missing)."""
    from vasctk.report.runs import _same_job

    typed = {"algo.lr_critic": "3e-4", "train.progress": "false", "seed": "1"}
    written = ["seed=1", "algo.lr_critic=0.0003", "train.progress=False"]
    assert _same_job(typed, written)
    assert not _same_job({**typed, "seed": "2"}, written)
    assert not _same_job({"algo": "sac"}, ["algo=sac_discrete"])
