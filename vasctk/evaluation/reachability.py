"""Certify the mixed anatomy sets: which (anatomy, target) pairs the scripted expert reaches.

Each target of each anatomy of the mixed sets gets ``EPISODES`` expert episodes (seeds
50000+, never used for training or evaluation) on the backend and wire of ``OVERRIDES``;
a target is kept when the expert reached it in every one. The record goes to
[`MANIFEST`][vasctk.phantoms.anatomy_sets.MANIFEST], which loading an anatomy then follows.
Run it with ``make anatomy-sets`` after changing the generator, the wire or the expert.
"""

from __future__ import annotations

import argparse
import json
import logging
import re
from concurrent.futures import ProcessPoolExecutor

from tqdm import tqdm

from ..config.compose import compose
from ..env.backends import make_backend
from ..env.make import assemble
from ..phantoms.anatomies import generate_anatomy, kind_of
from ..phantoms.anatomy_sets import MANIFEST, MIXED_SETS, geometry_digest, members
from .episodes import run_episode
from .expert import ExpertPolicy

log = logging.getLogger(__name__)

OVERRIDES = ("backend=mujoco",)
EPISODES = 3
MAX_STEPS = 500
SEED = 50000


def certify_anatomy(
    name: str,
    overrides: tuple[str, ...] = OVERRIDES,
    episodes: int = EPISODES,
    max_steps: int = MAX_STEPS,
) -> dict:
    """The expert's successes on each target of ``anat<seed>`` and the targets it kept."""
    found = re.fullmatch(r"anat(\d+)", name)
    assert found is not None, f"{name} is no generated anatomy (anat<seed>)"
    seed = int(found.group(1))
    tree = generate_anatomy(seed)
    cfg = compose(["obs=state", f"env.max_steps={max_steps}", *overrides])
    env = assemble(tree, make_backend(cfg.backend, tree, cfg.action.kind), cfg)
    successes = []
    try:
        for t in range(len(tree.targets)):
            env.set_target(t)
            expert = ExpertPolicy()
            runs = [run_episode(env, expert, SEED + 100 * t + k) for k in range(episodes)]
            successes.append(sum(r.success for r in runs))
    finally:
        env.close()
    return {
        "kind": kind_of(seed),
        "digest": geometry_digest(tree),
        "targets": len(tree.targets),
        "successes": successes,
        "kept": [t for t, n in enumerate(successes) if n == episodes],
    }


def certify(sets: list[str], workers: int = 2) -> dict:
    """Certify every anatomy of ``sets`` and write the manifest (other entries kept)."""
    names = [a for s in sets for a in members(s)]
    record = json.loads(MANIFEST.read_text()) if MANIFEST.exists() else {}
    table = record.get("anatomies", {})
    with ProcessPoolExecutor(workers) as pool:
        results = pool.map(certify_anatomy, names)
        for name, entry in tqdm(zip(names, results, strict=True), total=len(names),
                                desc="certify", unit="anatomy"):  # fmt: skip
            table[name] = entry
    record = {
        "measured_on": {
            "overrides": list(OVERRIDES),
            "episodes": EPISODES,
            "max_steps": MAX_STEPS,
            "seeds": f"{SEED}+",
        },
        "sets": {s: _counts(s, table) for s in MIXED_SETS},
        "anatomies": dict(sorted(table.items())),
    }
    MANIFEST.write_text(json.dumps(record, indent=1) + "\n")
    return record


def _counts(name: str, table: dict) -> dict:
    entries = [table[a] for a in members(name) if a in table]
    return {
        "anatomies": len(members(name)),
        "anatomies_kept": sum(bool(e["kept"]) for e in entries),
        "pairs": sum(e["targets"] for e in entries),
        "pairs_kept": sum(len(e["kept"]) for e in entries),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m vasctk.evaluation.reachability",
        description="Certify which targets of the mixed anatomy sets the expert reaches.",
    )
    parser.add_argument("--sets", nargs="+", default=MIXED_SETS, choices=MIXED_SETS)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    record = certify(args.sets, args.workers)
    for name, c in record["sets"].items():
        log.info(
            "%s: %d of %d (anatomy, target) pairs kept, %d of %d anatomies",
            name, c["pairs_kept"], c["pairs"], c["anatomies_kept"], c["anatomies"],
        )  # fmt: skip


if __name__ == "__main__":
    main()
