"""Plates drawn as vessel masks the way a user draws them (600 px = 150 mm, 4 px a mm):
tight bends, hairpins, side branches and an arch, each a (mask, outset, target) in pixels for
[`from_mask`][vasctk.phantoms.mask.from_mask]. ``make bench`` (section ``reach``) and the tests
measure which of them the scripted expert gets through (docs/physics.md)."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

PX_PER_MM = 4.0
Pixel = tuple[float, float]
Drawn = tuple[np.ndarray, Pixel, Pixel]


def _segment(a: Pixel, b: Pixel, n: int = 20) -> np.ndarray:
    return np.linspace(a, b, n)


def _arc(centre: Pixel, r: float, from_deg: float, to_deg: float, n: int = 40) -> np.ndarray:
    a = np.radians(np.linspace(from_deg, to_deg, n))
    return np.stack([centre[0] + r * np.cos(a), centre[1] - r * np.sin(a)], 1)  # rows go down


def _draw(lines: list[np.ndarray], width_mm: float) -> np.ndarray:
    img = np.zeros((600, 600), np.uint8)
    for line in lines:
        pts = np.round(line).astype(np.int32)
        cv2.polylines(img, [pts], False, 255, int(width_mm * PX_PER_MM))
    return img


def siphon(radius_mm: float) -> Drawn:
    """Up, over a 180° bend, down, under another 180° bend and up again (a carotid siphon's
    double curve), bends of ``radius_mm`` on the centerline, a 4 mm vessel."""
    r, x = radius_mm * PX_PER_MM, 300.0
    line = np.concatenate([
        _segment((x, 599), (x, 380)),
        _arc((x + r, 380), r, 180, 0),
        _segment((x + 2 * r, 380), (x + 2 * r, 440)),
        _arc((x + 3 * r, 440), r, 180, 360),
        _segment((x + 4 * r, 440), (x + 4 * r, 150)),
    ])  # fmt: skip
    return _draw([line], 4.0), (x, 599), (x + 4 * r, 170)


def s_bends(radius_mm: float) -> Drawn:
    """Four 90° bends of ``radius_mm`` (right, left, left, right): two S-bends, 4 mm vessel."""
    r = radius_mm * PX_PER_MM
    line = np.concatenate([
        _segment((300, 599), (300, 450)),
        _arc((300 + r, 450), r, 180, 90),
        _segment((300 + r, 450 - r), (380, 450 - r)),
        _arc((380, 450 - 2 * r), r, 270, 360),
        _segment((380 + r, 450 - 2 * r), (380 + r, 300)),
        _arc((380, 300), r, 0, 90),
        _segment((380, 300 - r), (300, 300 - r)),
        _arc((300, 300 - 2 * r), r, 270, 180),
        _segment((300 - r, 300 - 2 * r), (300 - r, 100)),
    ])  # fmt: skip
    return _draw([line], 4.0), (300, 599), (300 - r, 120)


def hairpin(radius_mm: float = 8.0) -> Drawn:
    """Up 87 mm, a 180° bend of ``radius_mm``, and 60 mm back down: the target near the end."""
    r = radius_mm * PX_PER_MM
    line = np.concatenate([
        _segment((250, 599), (250, 250)),
        _arc((250 + r, 250), r, 180, 0),
        _segment((250 + 2 * r, 250), (250 + 2 * r, 500)),
    ])  # fmt: skip
    return _draw([line], 4.0), (250, 599), (250 + 2 * r, 480)


def tortuous() -> Drawn:
    """A 3.5 mm vessel winding 2.5 periods of 44 mm at ±9 mm: bends of 5.4 mm radius."""
    t = np.linspace(0, 1, 300)
    x, y = 300 + 36 * np.sin(2 * np.pi * 2.5 * t), 520 - 440 * t
    line = np.concatenate([_segment((300, 599), (300, 520)), np.stack([x, y], 1)])
    return _draw([line], 3.5), (300, 599), (float(x[-10]), float(y[-10]))


def side_branch(angle_deg: float) -> Drawn:
    """A 5 mm vessel that goes on past a 3.5 mm branch leaving it at ``angle_deg``."""
    a = np.radians(angle_deg)
    branch = _segment((300, 360), (300 + 220 * np.sin(a), 360 - 220 * np.cos(a)))
    img = _draw([_segment((300, 599), (300, 60))], 5.0) | _draw([branch], 3.5)
    return img, (300, 599), (float(branch[-3][0]), float(branch[-3][1]))


def renal() -> Drawn:
    """A straight 4.5 mm vessel with a branch of the same width leaving it at 90°."""
    lines = [_segment((300, 599), (300, 60)), _segment((300, 330), (500, 330))]
    return _draw(lines, 4.5), (300, 599), (480, 330)


def arch(branch: int) -> Drawn:
    """Up a 6 mm trunk, over an arch of 30 mm radius and down: three 3.5 mm branches leave
    the arch's outer curve at 30°, 90° and 150°; the target in ``branch`` (0-2)."""
    body = np.concatenate([
        _segment((420, 599), (420, 300)),
        _arc((300, 300), 120, 0, 180),
        _segment((180, 300), (180, 560)),
    ])  # fmt: skip
    img = _draw([body], 6.0)
    tips = []
    for (cx, cy), deg in zip(_arc((300, 300), 120, 30, 150, 3), (30, 90, 150), strict=True):
        tip = (cx + 45 * np.cos(np.radians(deg)), cy - 150)
        img |= _draw([_segment((cx, cy), tip)], 3.5)
        tips.append(tip)
    return img, (420, 599), tips[branch]


DRAWN_PLATES: dict[str, Callable[[], Drawn]] = {
    "siphon, 5 mm bends": lambda: siphon(5.0),
    "siphon, 8 mm bends": lambda: siphon(8.0),
    "S-bends, 5 mm": lambda: s_bends(5.0),
    "hairpin, 8 mm": hairpin,
    "tortuous, 5.4 mm bends": tortuous,
    "renal-like 90° branch": renal,
    "side branch 60°": lambda: side_branch(60.0),
    "side branch 90°": lambda: side_branch(90.0),
    "arch, branch 0": lambda: arch(0),
    "arch, branch 1": lambda: arch(1),
    "arch, branch 2": lambda: arch(2),
}
