"""Pictures of phantoms: the lumen, the correct path coloured by distance to target, markers."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .tree import VesselTree


def show_phantom(
    tree: VesselTree,
    out: str | Path,
    target_index: int = 0,
    wire_xy: np.ndarray | None = None,
    title: str | None = None,
) -> Path:
    """Write a PNG of ``tree``; ``wire_xy`` (mm) overlays a guidewire or a tip trajectory."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    w, h = tree.plate_size
    mask = tree.lumen_mask(600)
    path = tree.correct_path(target_index)
    remaining = path.length - path.arclength
    fig, ax = plt.subplots(figsize=(6.4, 6.0), dpi=120)
    ax.imshow(mask, cmap="Greys", vmin=0, vmax=2.5, extent=(0, w, 0, h), origin="upper")
    sc = ax.scatter(
        path.points[:, 0], path.points[:, 1], c=remaining, cmap="viridis_r", s=4, zorder=3
    )
    fig.colorbar(sc, ax=ax, fraction=0.046, pad=0.04, label="distance to target along path (mm)")
    ax.plot(
        *tree.nodes[tree.outset],
        marker="o",
        ms=9,
        color="tab:blue",
        ls="",
        label="outset",
        zorder=4,
    )
    for i, t in enumerate(tree.targets):
        ax.plot(
            *tree.nodes[t],
            marker="*",
            ms=16 if i == target_index else 10,
            color="tab:red" if i == target_index else "tab:orange",
            ls="",
            zorder=4,
            label="target"
            if i == target_index
            else ("other targets" if i == 0 or (i == 1 and target_index == 0) else None),
        )
    if wire_xy is not None and len(wire_xy):
        ax.plot(wire_xy[:, 0], wire_xy[:, 1], color="tab:red", lw=1.2, zorder=5, label="wire")
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(
        title
        or f"{tree.name}: correct path {path.length:.0f} mm, "
        f"{len(tree.branch_points())} bifurcations"
    )
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def show_set(trees: list[VesselTree], out: str | Path, title: str, columns: int = 8) -> Path:
    """A PNG grid of ``trees`` (lumen, outset, targets), each captioned with its name."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = -(-len(trees) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(1.9 * columns, 2.0 * rows + 0.4), dpi=100)
    for ax in np.atleast_1d(axes).flat:
        ax.axis("off")
    for ax, tree in zip(np.atleast_1d(axes).flat, trees, strict=False):
        w, h = tree.plate_size
        ax.imshow(tree.lumen_mask(300), cmap="Greys", vmin=0, vmax=2.5, extent=(0, w, 0, h))
        ax.plot(*tree.nodes[tree.outset], "o", ms=4, color="tab:blue")
        for t in tree.targets:
            ax.plot(*tree.nodes[t], "*", ms=7, color="tab:red")
        ax.set_title(f"{tree.name} ({len(tree.targets)})", fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
