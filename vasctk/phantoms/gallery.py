"""Pictures of the mixed anatomy sets, one grid a set: ``python -m vasctk.phantoms.gallery
<folder>`` (``make gallery``) writes ``anatomies_<set>.png`` there."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from . import load
from .anatomy_sets import MIXED_SETS, anatomy_set, members
from .render import show_set


def draw_sets(folder: Path) -> list[Path]:
    from ..config.schema import PhantomConfig

    out = []
    for name in MIXED_SETS:
        trees = [load(PhantomConfig(name=a)) for a in anatomy_set(name)]
        left_out = len(members(name)) - len(trees)
        title = (
            f"{name}: {len(trees)} anatomies, {sum(len(t.targets) for t in trees)} certified "
            f"targets (stars)" + (f", {left_out} anatomies left out" if left_out else "")
        )
        out.append(show_set(trees, folder / f"anatomies_{name}.png", title))
    return out


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    for path in draw_sets(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/gallery")):
        logging.getLogger(__name__).info("wrote %s", path)
