"""Learning that a trivial policy cannot fake: a real training run on the one-fork phantom,
whose target daughter is not the one straight ahead, scored against always-forward and
random on the same evaluation episodes."""

from vasctk.env.core import make_env
from vasctk.evaluation import run_episodes
from vasctk.evaluation.policies import agent_policy, scripted
from vasctk.train.artifacts import load_agent

from .conftest import vasctk


def test_sac_discrete_learns_to_steer_into_the_side_daughter(tmp_path):
    run_dir = tmp_path / "run"
    # sync mode: one process, so a loaded CI machine slows it down but cannot reorder it
    res = vasctk(
        "train",
        "experiment=fork_state",
        "train.mode=sync",
        "train.progress=false",
        f"hydra.run.dir={run_dir}",
        timeout=1200,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    agent, cfg = load_agent(run_dir, "best")
    env = make_env(cfg)
    seeds = [cfg.eval.seed + i for i in range(20)]
    threshold = cfg.reward.force_threshold

    def success(policy) -> float:
        return float(run_episodes(env, policy, seeds, threshold)["success"].mean())

    learned = success(agent_policy(agent, discrete=True))
    forward = success(scripted("forward", True))
    random = success(scripted("random", True, seed=0))
    env.close()
    # measured: learned 0.8-1.0 over seeds 0-2 at 3k steps; forward 0.3, random 0.05
    assert forward <= 0.5 and random <= 0.3, (forward, random)
    assert learned >= max(forward, random) + 0.3, (learned, forward, random)
