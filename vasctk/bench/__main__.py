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


def parse(argv: list[str] | None) -> list[str]:
    """The sections to measure (all of them when none is named), or ``["publish"]`` or
    ``["table"]``; an unknown word ends the program with argparse's usage message."""
    parser = argparse.ArgumentParser(
        prog="python -m vasctk.bench",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    words = (*SECTIONS, "publish", "table")
    # no `choices=`: argparse checks an empty nargs="*" list against them and refuses it
    parser.add_argument("what", nargs="*", help=f"any of {', '.join(words)}")
    what = parser.parse_args(argv).what
    unknown = [w for w in what if w not in words]
    if unknown:
        parser.error(f"unknown {' '.join(unknown)}: use {', '.join(words)}")
    if {"publish", "table"} & set(what) and len(what) > 1:
        parser.error("publish and table take no sections")
    return what or list(SECTIONS)


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    what = parse(argv)
    try:
        if what in (["publish"], ["table"]):
            if what == ["publish"]:
                log.info("published %s", publish(OUT))
            log.info("speed tables of %s from %s", ", ".join(map(str, PAGES)),
                     write_tables(list(PAGES)))  # fmt: skip
            return 0
        results = {name: importlib.import_module(f".{name}", __package__).run() for name in what}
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
