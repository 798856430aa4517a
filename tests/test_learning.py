"""Learning that a trivial policy cannot fake: a real training run on the one-fork phantom,
whose target daughter is not the one straight ahead, scored against always-forward and
random on the same evaluation episodes."""

import pytest

from vasctk.env.make import make_env
from vasctk.evaluation import run_episodes
from vasctk.evaluation.policies import agent_policy, scripted
from vasctk.runs.artifacts import load_agent

from .conftest import slow, vasctk


@pytest.mark.timeout(1200)  # 28 s on an idle 2-core machine, 190 s on a loaded one
def test_sac_discrete_learns_to_steer_into_the_side_daughter(tmp_path):
    run_dir = tmp_path / "run"
    # sync mode: one process, so a loaded CI machine slows it down but cannot reorder it
    res = vasctk(
        "train",
        "experiment=fork_state",
        "train.mode=sync",
        "train.progress=false",
        f"hydra.run.dir={run_dir}",
        timeout=slow(1200),
    )
    assert res.returncode == 0, res.stderr[-3000:]
    agent, cfg = load_agent(run_dir, "best")
    env = make_env(cfg)
    # episodes the checkpoint was not selected on (training evaluates on seeds 10000+)
    seeds = [20_000 + i for i in range(30)]

    def success(policy) -> float:
        return float(run_episodes(env, policy, seeds)["success"].mean())

    learned = success(agent_policy(agent, discrete=True))
    forward = success(scripted("forward", True))
    random = success(scripted("random", True, seed=0))
    env.close()
    # Always-forward succeeds when the random start roll happens to point the tip into the
    # target daughter: 30-55 % depending on the episodes; random 5 %.
    assert forward <= 0.65 and random <= 0.3, (forward, random)
    # measured on these episodes: learned 1.0, 0.7, 0.93 (seeds 0-2), forward 0.4, random 0.07
    assert learned >= 0.65 and learned >= forward + 0.2, (learned, forward, random)
