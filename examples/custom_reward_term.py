"""Add a reward term of your own and train with it.

    python examples/custom_reward_term.py --out outputs/examples/reward

The terms live in `my_reward_terms.py` beside this file; `reward.extra_terms` names them by
import path and they are summed with the chosen reward's own terms. Each term's value is in
the step info as `reward_<name>`, so an episode can be taken apart term by term.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections import defaultdict
from pathlib import Path

from vasctk import api
from vasctk.evaluation.expert import ExpertPolicy
from vasctk.evaluation.policies import start_episode

sys.path.insert(0, str(Path(__file__).resolve().parent))  # my_reward_terms, in every process

log = logging.getLogger("example")
TERMS = "reward.extra_terms=[my_reward_terms:WallContact,my_reward_terms:Progress]"


def expert_episode_by_term(seed: int = 0) -> dict[str, float]:
    """One scripted-expert episode on `fork`: the sum of each reward term."""
    env = api.make_env(["phantom=fork", "reward=dense", TERMS])
    policy = ExpertPolicy()
    obs, _ = env.reset(seed=seed)
    start_episode(policy, env)
    sums: dict[str, float] = defaultdict(float)
    while True:
        res = env.step(policy(obs))
        obs = res.observation
        for key, value in res.info.items():
            if key.startswith("reward_"):
                sums[key.removeprefix("reward_")] += value
        if res.terminated or res.truncated:
            break
    env.close()
    return dict(sums)


def main(out: Path, steps: int) -> Path:
    for term, total in expert_episode_by_term().items():
        log.info("expert episode, term %-12s %+8.1f", term, total)
    overrides = ["experiment=fork_state", "reward=dense", TERMS, "train.mode=sync",
                 f"train.total_steps={steps}", f"train.eval_every={steps}",
                 "train.progress=false"]  # fmt: skip
    if steps < 1000:  # a smoke run: start learning at once
        overrides += ["algo.random_steps=100", "algo.learning_starts=64"]
    return api.train(overrides, out / "run")


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/examples/reward"),
        help="the folder it writes into (default: %(default)s)",
    )
    parser.add_argument(
        "--steps", type=int, default=3000, help="environment steps to run (default: %(default)s)"
    )
    args = parser.parse_args()
    log.info("trained -> %s", main(args.out, args.steps))
