"""Train, evaluate on held-out episodes and report, from Python, in a few lines.

    python examples/train_evaluate_report.py --out outputs/examples/tutorial

The default trains SAC-Discrete on path features on the one-fork phantom (`experiment=
fork_state`, 3k env steps, a few minutes on a laptop CPU) for two seeds, evaluates each
run's best checkpoint on 20 episodes it was not selected on, and writes a report with
learning curves. `--quick` runs a 200-step smoke version (what the test runs).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from vasctk import api

log = logging.getLogger("example")


def main(out: Path, quick: bool) -> Path:
    steps = ["train.total_steps=200", "train.eval_every=200", "algo.random_steps=100",
             "algo.learning_starts=64"] if quick else []  # fmt: skip
    runs = []
    for seed in (0, 1):
        overrides = ["experiment=fork_state", f"seed={seed}", "train.progress=false", *steps]
        runs.append(api.train(overrides, out / f"seed{seed}"))
    for run in runs:
        # seeds 20000+: episodes the checkpoint was not selected on
        held_out = ["eval.episodes=20", "eval.seed=20000", "eval.checkpoint=best"]
        episodes = api.evaluate(run, held_out)
        log.info("%s: held-out success %.0f %%", run.name, 100 * episodes.success.mean())
    return api.report(runs, out / "report", note="examples/train_evaluate_report.py")


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/examples/tutorial"),
        help="the folder it writes into (default: %(default)s)",
    )
    parser.add_argument("--quick", action="store_true", help="a 200-step smoke run")
    args = parser.parse_args()
    log.info("report: %s", main(args.out, args.quick))
