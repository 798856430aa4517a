"""Torque transmission along the wire: per-link torsional springs held back by wall friction.

The robot turns the proximal end; each link of the shaft turns only as far as the twist of its
neighbours can overcome the friction of the walls pressing on it, and the tip turns last. In a
straight, free vessel nothing holds the shaft and the tip follows the robot 1:1; in a curved
vessel the links pressed against the walls store twist, the tip lags, and when the stored
torque breaks a stuck link free it slips further than the torque that freed it (kinetic
friction below static): the tip whips round.

The model is quasi-static (a wire's rotational inertia is negligible at the robot's speeds):
each step it finds the link angles that minimise

    E(φ) = Σ_i ½ k_i (φ_{i-1} − φ_i)²  +  Σ_i T_i |φ_i − φ_i⁰|

with φ_0 the robot's angle, φ⁰ the angles at the start of the step, k_i = GJ / L_i the
torsional stiffness of link i and T_i = μ N_i (r + reach_i) the friction torque of the normal
force N_i on it (r the wire's radius; for the bent tip, the reach of its bend off the axis).
E is convex; its minimum is found exactly by an active-set method: guess which links stick
(φ_i = φ_i⁰) and which slip (spring torque = ±T_i), solve the tridiagonal equilibrium, move
the links whose guess the solution contradicts, repeat.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded


class TorsionChain:
    """Angles (rad) of ``n`` links behind a driven proximal end; the last is the tip."""

    def __init__(
        self,
        stiffness: np.ndarray,
        kinetic_ratio: float = 0.6,
    ) -> None:
        self.k = np.asarray(stiffness, dtype=float)
        if self.k.ndim != 1 or len(self.k) < 1 or np.any(self.k <= 0):
            raise ValueError("torsion: need one positive stiffness per link")
        if not 0.0 < kinetic_ratio <= 1.0:
            raise ValueError(f"torsion: kinetic_ratio={kinetic_ratio} must be in (0, 1]")
        self.kinetic_ratio = kinetic_ratio
        self.phi = np.zeros(len(self.k))
        self._state = np.zeros(len(self.k), int)
        self._drive = 0.0

    def reset(self, angle: float) -> None:
        """No twist stored: every link at ``angle``."""
        self.phi[:] = angle
        self._state[:] = 0
        self._drive = angle

    @property
    def tip(self) -> float:
        return float(self.phi[-1])

    def step(self, drive: float, friction: np.ndarray) -> float:
        """Turn the proximal end to ``drive`` against static friction torques ``friction``
        (one per link, ≥ 0) and return the tip's angle."""
        start = self.phi.copy()
        friction = np.maximum(np.asarray(friction, dtype=float), 0.0)
        self._relax(drive, start, friction)
        # links that broke free slide on against kinetic friction, releasing stored twist
        slipped = np.abs(self.phi - start) > 1e-9
        if self.kinetic_ratio < 1.0 and slipped.any():
            self._relax(drive, start, np.where(slipped, self.kinetic_ratio * friction, friction))
        self._drive = drive
        return self.tip

    def _relax(self, drive: float, start: np.ndarray, friction: np.ndarray) -> None:
        k, n = self.k, len(self.k)
        k_out = np.append(k[1:], 0.0)  # link i: spring k[i] towards the robot, k[i+1] beyond
        # 0: stuck; ±1: slipping that way. First guess: the links that slipped last step slip
        # on, if the robot still turns that way; at a reversal, every link turns with it.
        turn = int(np.sign(drive - self._drive))
        state = np.where(self._state == turn, turn, 0) if turn else np.zeros(n, int)
        if not state.any():
            state = np.full(n, turn)
        self.iterations = 0
        for self.iterations in range(1, 2 * n + 3):
            stuck = state == 0
            bands = np.zeros((3, n))
            bands[0, 1:] = np.where(stuck[:-1], 0.0, k_out[:-1])  # φ_{i+1} in row i
            bands[1] = np.where(stuck, 1.0, -(k + k_out))
            bands[2, :-1] = np.where(stuck[1:], 0.0, k[1:])  # φ_{i-1} in row i
            rhs = np.where(stuck, start, state * friction)
            if not stuck[0]:
                rhs[0] -= k[0] * drive
            phi = solve_banded((1, 1), bands, rhs)
            left = np.concatenate(([drive], phi[:-1]))
            right = np.append(phi[1:], 0.0)
            torque = k * (left - phi) + k_out * (right - phi)
            new = state.copy()
            breaks = stuck & (np.abs(torque) > friction * (1 + 1e-9) + 1e-12)
            new[breaks] = np.sign(torque[breaks]).astype(int)
            backwards = ~stuck & ((phi - start) * state < 0)
            new[backwards] = 0
            if np.array_equal(new, state):
                break
            state = new
        self.phi[:] = phi
        self._state = state
