"""``python -m vasctk.bench [env] [learning] [robot] [reach] [torsion]``: the benchmarks,
written with the machine and commit to ``outputs/bench.json`` (all sections by default).
``python -m vasctk.bench publish`` copies that file under ``docs/benchmarks/`` and rebuilds
the speed tables; ``python -m vasctk.bench table`` only rebuilds them.

Medians of repeated measurements in one process; compare ratios from one run, not absolute
numbers across runs, on a shared machine.
"""

from __future__ import annotations

import argparse
import importlib
import logging
from pathlib import Path

from .record import BenchFileError, publish, write
from .table import write_tables

log = logging.getLogger("vasctk.bench")
SECTIONS = ("env", "learning", "robot", "reach", "torsion")
OUT = Path("outputs/bench.json")
PAGES = (Path("README.md"), Path("docs/guide/benchmarks.md"))


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    parser = argparse.ArgumentParser(prog="python -m vasctk.bench", description=__doc__)
    parser.add_argument(
        "what",
        nargs="*",
        choices=[*SECTIONS, "publish", "table"],
        help="sections to measure (all by default), or publish / table",
    )
    args = parser.parse_args(argv)
    try:
        if "publish" in args.what or "table" in args.what:
            if len(args.what) > 1:
                parser.error("publish and table take no sections")
            if "publish" in args.what:
                log.info("published %s", publish(OUT))
            log.info("speed tables of %s from %s", ", ".join(map(str, PAGES)),
                     write_tables(list(PAGES)))  # fmt: skip
            return 0
        results = {
            name: importlib.import_module(f".{name}", __package__).run()
            for name in (args.what or SECTIONS)
        }
        write(results, OUT)
    except BenchFileError as e:
        log.error("%s", e)
        return 2
    for section, values in results.items():
        for k, v in values.items():
            log.info("%-8s %-40s %s", section, k, f"{v:.4g}" if isinstance(v, float) else v)
    log.info("-> %s", OUT)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
