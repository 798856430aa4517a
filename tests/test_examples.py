"""Every script in examples/ runs, as a user runs it, and does what its docstring says."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from .conftest import slow

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name: str, *args: str, timeout: int = 600) -> str:
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True, text=True, timeout=slow(timeout),
    )  # fmt: skip
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    return res.stdout + res.stderr


def test_every_example_is_listed_and_tested():
    listed = (EXAMPLES / "README.md").read_text()
    tested = Path(__file__).read_text()
    for script in EXAMPLES.glob("*.py"):
        assert script.name in listed, f"{script.name} missing from examples/README.md"
        if script.name != "my_reward_terms.py":  # imported by custom_reward_term.py
            assert f'"{script.name}"' in tested, f"{script.name} has no test"


def test_train_evaluate_report(tmp_path):
    run_example("train_evaluate_report.py", "--quick", "--out", str(tmp_path))
    runs = pd.read_csv(tmp_path / "report" / "runs.csv")
    assert sorted(runs.seed) == [0, 1] and (runs.status == "complete").all()
    for seed in (0, 1):
        (summary,) = (tmp_path / f"seed{seed}" / "eval").glob("paper-best-*/summary.csv")
        assert pd.read_csv(summary).n.iloc[0] == 20
    assert "![Learning curves" in (tmp_path / "report" / "report.md").read_text()


def test_phantom_from_mask(tmp_path):
    # on MuJoCo the expert reached the left daughter's target in 10 of 10 episodes,
    # always-forward in 1 of 10 and random in none
    run_example("phantom_from_mask.py", "--episodes", "5", "--out", str(tmp_path))
    success = {
        p: pd.read_csv(tmp_path / p / "episodes.csv").success.mean()
        for p in ("expert", "forward", "random")
    }
    assert success["expert"] == 1.0
    assert success["forward"] <= 0.4 and success["random"] < 1.0


def test_custom_reward_term(tmp_path):
    out = run_example("custom_reward_term.py", "--steps", "200", "--out", str(tmp_path))
    terms = {
        line.split("term")[1].split()[0]: float(line.split()[-1])
        for line in out.splitlines()
        if "expert episode, term" in line
    }
    assert set(terms) == {"dense", "safe", "wall_contact", "progress"}
    assert terms["wall_contact"] < 0 < terms["progress"]
    assert "my_reward_terms:WallContact" in (tmp_path / "run" / "config.yaml").read_text()
    df = pd.read_parquet(tmp_path / "run" / "metrics.parquet")
    assert df[df.phase == "train"].step.max() == 200


def test_replay_recording(tmp_path):
    run_example("replay_recording.py", "--episodes", "2", "--out", str(tmp_path))
    expert = pd.read_csv(tmp_path / "eval_expert" / "episodes.csv")
    forward = pd.read_csv(tmp_path / "eval_forward" / "episodes.csv")
    assert (expert.action_agreement == 1.0).all()
    assert forward.action_agreement.mean() < 1.0


def test_drive_emulator(tmp_path):
    run_example("drive_emulator.py", "--steps", "10", "--out", str(tmp_path))
    ep = pd.read_csv(tmp_path / "eval" / "episodes.csv")
    assert ep.steps.iloc[0] == 10 and ep.progress.iloc[0] > 0.05  # the wire went in


def test_stock_library_loops(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = run_example("stock_library_loops.py", "--steps", "128", "--out", str(tmp_path))
    assert "'frames': 100.0" in out  # 2 envs x 50 steps through TorchRL's SerialEnv
    assert (tmp_path / "ppo_cnn.zip").is_file()  # PPO trained and saved
    assert "SB3 PPO (CnnPolicy, 128 steps): mean return" in out


def test_every_examples_help_gives_its_whole_first_paragraph_and_its_options():
    for script in sorted(EXAMPLES.glob("*.py")):
        if script.name == "my_reward_terms.py":
            continue
        text = run_example(script.name, "--help", timeout=60)
        description = " ".join(text.split("\n\n")[1].split())
        assert description.endswith("."), (script.name, description)
        for line in text.splitlines():
            if line.strip().startswith("--") and "--help" not in line:
                assert len(line.split()) > 2, (script.name, line)  # the option has a help text
