"""Record episodes, then replay them as a backend: the same env, rewards and evaluation, fed
from disk instead of the simulator (what you do with a recording from the real robot).

    python examples/replay_recording.py --out outputs/examples/replay

Records the scripted expert on `fork` (`vasctk record policy=expert`), checks the recording
(`vasctk record check`), and evaluates two policies on the replay: the expert agrees with
the recorded actions at every step, always-forward only where the expert went straight.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from vasctk import api
from vasctk.evaluation.policies import scripted
from vasctk.evaluation.recorder import record
from vasctk.recordings import Recording

log = logging.getLogger("example")
PHANTOM = ["phantom=fork", "obs.image_size=64", "env.max_steps=200"]


def main(out: Path, episodes: int) -> dict[str, float]:
    rec_dir = out / "recording"
    record(api.compose(PHANTOM), rec_dir, scripted("expert", discrete=True), episodes, False)
    recording = Recording(rec_dir)
    problems = recording.check()  # checksums, step counts, array shapes
    log.info("recorded %d episodes, %s", len(recording), problems or "no problems found")
    agreement = {}
    for policy in ("expert", "forward"):
        replay = [*PHANTOM, "backend=replay", f"backend.path={rec_dir}",
                  f"eval.episodes={episodes}"]  # fmt: skip
        ep = api.evaluate_policy(policy, replay, out / f"eval_{policy}")
        agreement[policy] = float(ep.action_agreement.mean())
        log.info("%s on the replay: agrees with the recorded actions at %.0f %% of steps",
                 policy, 100 * agreement[policy])  # fmt: skip
    return agreement


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/examples/replay"),
        help="the folder it writes into (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes", type=int, default=3, help="episodes to run (default: %(default)s)"
    )
    args = parser.parse_args()
    main(args.out, args.episodes)
