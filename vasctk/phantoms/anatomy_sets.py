"""Named anatomy sets: the thesis's Y-fork sets and the larger mixed sets of
[`anatomies`][vasctk.phantoms.anatomies], whose (anatomy, target) pairs are certified reachable.

``anatomy_sets.json`` (beside this file, written by ``make anatomy-sets``) records, for each
generated anatomy of a mixed set, which of its targets the scripted expert reached in every
one of its certification episodes, on the backend and wire named there. Loading an anatomy
keeps those targets only; an anatomy with none is left out of its set. The counts of what was
dropped are in the file and in docs/anatomies.md.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from pathlib import Path

import numpy as np

from .tree import PhantomError, VesselTree

MANIFEST = Path(__file__).with_name("anatomy_sets.json")

# Seeds of each set; the sets never share one, so a test anatomy is never trained on. The
# thesis's sets (train / val / test) hold Y-fork trees ``proc<seed>``; the mixed sets hold
# ``anat<seed>`` of all four kinds, as many of each.
ANATOMY_SETS: dict[str, list[int]] = {
    "train": [0, 1, 2, 3],
    "val": [100, 101],
    "test": [200, 201, 202, 203, 204],
    "mixed_train": list(range(1000, 1032)),
    "mixed_val": list(range(2000, 2008)),
    "mixed_test": list(range(3000, 3024)),
}
PREFIX = {"train": "proc", "val": "proc", "test": "proc"}  # the others: anat
MIXED_SETS = [name for name in ANATOMY_SETS if name not in PREFIX]


def geometry_digest(tree: VesselTree) -> str:
    """A short digest of the plate's centerline, radii and targets (to 0.01 mm): the
    certification holds for this geometry only."""
    h = hashlib.sha256()
    for a in (tree.nodes, tree.radius, tree.nodes[tree.targets]):
        h.update(np.round(np.asarray(a, dtype=np.float64), 2).tobytes())
    return h.hexdigest()[:16]


@cache
def manifest() -> dict:
    """The certification record (shipped with the package)."""
    if not MANIFEST.exists():
        raise PhantomError(
            f"{MANIFEST} is missing (an install without vasctk's package data?): without it "
            "no generated anatomy's targets are certified; reinstall, or rebuild it with "
            "make anatomy-sets"
        )
    try:
        data = json.loads(MANIFEST.read_text())
    except json.JSONDecodeError as e:
        raise PhantomError(
            f"{MANIFEST}: not valid JSON ({e}); rebuild it: make anatomy-sets"
        ) from None
    if not isinstance(data.get("anatomies"), dict):
        raise PhantomError(f"{MANIFEST}: no 'anatomies' table; rebuild it: make anatomy-sets")
    return data


def certified_targets(tree: VesselTree) -> VesselTree:
    """``tree`` with only the targets its certification kept (unchanged when the anatomy was
    never certified). Refuses a tree whose geometry differs from the certified one."""
    entry = manifest()["anatomies"].get(tree.name)
    if entry is None:
        return tree
    if entry["digest"] != geometry_digest(tree):
        raise PhantomError(
            f"anatomy {tree.name}: its geometry differs from the one {MANIFEST.name} "
            "certified (the generator changed); rebuild the certification: make anatomy-sets"
        )
    if not entry["kept"]:
        raise PhantomError(
            f"anatomy {tree.name}: the scripted expert reached none of its targets at "
            f"certification ({MANIFEST.name}), so it belongs to no set; pick another anatomy"
        )
    tree.targets = [tree.targets[i] for i in entry["kept"]]
    return tree


def members(name: str) -> list[str]:
    """Every anatomy a set was drawn from, certified or not."""
    if name not in ANATOMY_SETS:
        raise PhantomError(f"unknown anatomy set '{name}': choose one of {', '.join(ANATOMY_SETS)}")
    prefix = PREFIX.get(name, "anat")
    return [f"{prefix}{s}" for s in ANATOMY_SETS[name]]


def anatomy_set(name: str) -> list[str]:
    """Phantom names of a named set, less the anatomies whose certification kept no target."""
    table = manifest()["anatomies"]
    return [a for a in members(name) if a not in table or table[a]["kept"]]
