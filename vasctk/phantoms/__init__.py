"""Vessel phantoms: built-in plates, generated anatomies and user masks, with correct paths."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

from .anatomies import generate_anatomy
from .anatomy_sets import ANATOMY_SETS, anatomy_set, certified_targets, members
from .builtin import BUILTIN
from .mask import from_mask
from .procedural import GeneratorParams, generate
from .tree import PhantomError, VesselTree

if TYPE_CHECKING:
    from ..config.schema import PhantomConfig

__all__ = ["ANATOMY_SETS", "PhantomError", "VesselTree", "anatomy_set", "available", "load"]


def pixel_pair(value: Any, key: str) -> tuple[float, float]:
    """``[col, row]`` (ints or floats) → a float pair, or a PhantomError naming ``key``."""
    try:
        col, row = (float(v) for v in value)
    except (TypeError, ValueError):
        raise PhantomError(f"{key}={value!r}: give [col,row] in image pixels") from None
    return col, row


def available() -> list[str]:
    """Names `phantom.name` accepts (besides ``mask``)."""
    sets = [a for name in ANATOMY_SETS for a in members(name)]
    return [*sorted(BUILTIN), "proc<seed>", "anat<seed>", *sets]


def load(cfg: PhantomConfig) -> VesselTree:
    """Build the phantom a [`PhantomConfig`][vasctk.config.schema.PhantomConfig] describes."""
    name = cfg.name
    if name in BUILTIN:
        tree = BUILTIN[name]()
    elif m := re.fullmatch(r"proc(\d+)", name):
        params = GeneratorParams(
            n_bifurcations=cfg.n_bifurcations,
            tortuosity=cfg.tortuosity,
            radius_min=cfg.radius_min,
            radius_max=cfg.radius_max,
        )
        tree = generate(int(m.group(1)), params)
    elif m := re.fullmatch(r"anat(\d+)", name):
        tree = certified_targets(generate_anatomy(int(m.group(1))))
    elif name == "mask":
        if not cfg.mask_path:
            raise PhantomError("phantom=mask needs phantom.mask_path=<file.png>")
        if len(cfg.outset_px) != 2 or not cfg.targets_px:
            raise PhantomError(
                "phantom=mask needs phantom.outset_px=[col,row] and "
                "phantom.targets_px=[[col,row],...] in image pixels"
            )
        targets = [pixel_pair(t, f"phantom.targets_px[{i}]") for i, t in enumerate(cfg.targets_px)]
        tree = from_mask(
            cfg.mask_path,
            pixel_pair(cfg.outset_px, "phantom.outset_px"),
            targets,
            plate_width_mm=cfg.plate_width_mm,
        )
    else:
        raise PhantomError(
            f"unknown phantom '{name}': use one of {', '.join(sorted(BUILTIN))}, proc<seed> "
            "(e.g. proc0), anat<seed> (e.g. anat1000), mask, or for training across anatomies "
            f"set:<name> with a set of {', '.join(ANATOMY_SETS)}"
        )
    tree.depth = cfg.depth
    tree.correct_path(cfg.target)  # fail now, not mid-episode, on a bad target index
    return tree
