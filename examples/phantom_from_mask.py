"""Your own phantom from a mask: draw (or photograph and threshold) a plate, give the
insertion point and a target, and check that the scripted expert reaches it before you train.

    python examples/phantom_from_mask.py --out outputs/examples/mask

The mask is a white-on-black PNG of the lumen (here drawn with OpenCV: a trunk with a Y fork
whose left daughter leads to the target). `vasctk` finds the centre lines, the radii and the
forks from it; `vasctk phantom show` draws what it found, with the correct path.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import cv2
import numpy as np

from vasctk import api

log = logging.getLogger("example")


def draw_plate(path: Path, size: int = 600) -> Path:
    """A 600 px plate (0.25 mm a pixel): trunk up the middle, forking at a third of the way."""
    mask = np.zeros((size, size), np.uint8)
    width = 18  # px: a 4.5 mm lumen
    cv2.line(mask, (300, 599), (300, 380), 255, width)
    cv2.line(mask, (300, 380), (200, 150), 255, width)  # left daughter: the target's
    cv2.line(mask, (300, 380), (420, 140), 255, width)  # right daughter
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), mask)
    return path


def main(out: Path, episodes: int) -> dict[str, float]:
    mask = draw_plate(out / "plate.png")
    # backend=mujoco: its expert reaches the target in 10 of 10 episodes and always-forward,
    # which drifts into the right daughter, in 1 of 10 (PyBullet's default wire: the expert
    # 6 of 10 into the right daughter; docs/guide/simulators.md)
    phantom = ["phantom=mask", f"phantom.mask_path={mask}", "phantom.outset_px=[300,599]",
               "phantom.targets_px=[[205,160]]", "env.max_steps=300", "backend=mujoco"]  # fmt: skip
    success = {}
    for policy in ("expert", "forward", "random"):
        ep = api.evaluate_policy(policy, [*phantom, f"eval.episodes={episodes}"], out / policy)
        success[policy] = float(ep.success.mean())
        log.info("%s: success %.0f %%, progress %.2f", policy, 100 * success[policy],
                 ep.progress.mean())  # fmt: skip
    return success


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/examples/mask"),
        help="the folder it writes into (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes", type=int, default=10, help="episodes to run (default: %(default)s)"
    )
    args = parser.parse_args()
    main(args.out, args.episodes)
