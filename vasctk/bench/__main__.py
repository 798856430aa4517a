"""`python -m vasctk.bench [env|learning|robot|reach|torsion]`: the benchmarks, written to
outputs/bench.json.

Medians of repeated measurements in one process; compare ratios from one run, not absolute
numbers across runs, on a shared machine.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

log = logging.getLogger("vasctk.bench")


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    every = ["env", "learning", "robot", "reach", "torsion"]
    which = (argv if argv is not None else sys.argv[1:]) or every
    results: dict = {}
    if "env" in which:
        from .env import run as run_env

        results["env"] = run_env()
    if "learning" in which:
        from .learning import run as run_learning

        results["learning"] = run_learning()
    if "robot" in which:
        from .robot import run as run_robot

        results["robot"] = run_robot()
    if "reach" in which:
        from .reach import run as run_reach

        results["reach"] = run_reach()
    if "torsion" in which:
        from .torsion import run as run_torsion

        results["torsion"] = run_torsion()
    out = Path("outputs/bench.json")
    out.parent.mkdir(exist_ok=True)
    old = json.loads(out.read_text()) if out.exists() else {}
    old.update(results)
    out.write_text(json.dumps(old, indent=2))
    for section, values in results.items():
        for k, v in values.items():
            log.info("%-8s %-40s %s", section, k, f"{v:.4g}" if isinstance(v, float) else v)
    log.info("-> %s", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
