"""MuJoCo backend: the guidewire as a planar chain of elastic hinges, driven at its proximal
end by a 2-DOF robot.

The robot's carriage slides along the insertion axis (a velocity servo whose force falls
with the speed it reaches, so a jammed wire stalls it); the shaft links follow, each joined
to the one behind by a hinge about the plate normal whose stiffness k = EI / L pulls it
back to straight. MuJoCo's ``discrete``
integrator solves the step in the metric M + hD + h²K, so the stiffness and damping are
implicit: a shaft with a floppier distal segment steps stably at 17-25 ms, where
PyBullet's joint motors need a constraint row per joint per substep.

The tip is the plate's projection of a pre-bent tip (as ``backend.wire.tip_model=planar``
in PyBullet): the robot's roll sets the rest angle of the tip's joints to the pre-bend ×
cos(roll), so one roll points it left, right or straight ahead. The chain never leaves the
plate's mid-plane (its joints are all about the normal), so the plate's floor and ceiling
carry no load and are not modelled.

Walls are the convex pieces of [`wall_slabs`][vasctk.physics.walls.wall_slabs] behind the lumen's
outline (as boxes or as their convex hulls), the same geometry PyBullet collides with.

Units inside the simulation: mm, g, s. The force reported (N) is what resists the robot
along the insertion axis: the walls' contacts, not the wire's own inertia.
"""

from __future__ import annotations

import copy
import logging
import time
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from ..config.backends import MujocoWireParams
from ..config.validate import check_wire
from .backend import Backend, RobotCommand, StartState, Telemetry, step_rerun_finer
from .torsion import TorsionChain
from .walls import wall_outline, wall_slabs
from .wire import roll_schedule, shaft_lengths, tip_rest

if TYPE_CHECKING:
    from ..phantoms.tree import VesselTree

log = logging.getLogger(__name__)
# MuJoCo prints its warnings (e.g. a non-convex line search in a step the solver still
# finishes) to stdout; they go to the log instead, and a step that went unstable is caught
# by its warning counters (mjWARN_BADQACC) and rerun finer
mujoco.set_mju_user_warning(lambda message: log.debug("MuJoCo: %s", message))

N_PER_UNIT = 1e-6  # g·mm/s² in newtons
SETTLE_STEPS = 10  # steps of SETTLE_DT at reset, for the tip to take its rest shape
SETTLE_DT = 0.02


class MujocoBackend(Backend):
    """Simulated wire in a phantom; deterministic for a given start and command sequence."""

    def __init__(self, phantom: VesselTree, params: MujocoWireParams | None = None) -> None:
        self.phantom = phantom
        self.params = prm = params or MujocoWireParams()
        check_wire(prm)  # a wire built in code was never composed
        longest = max(phantom.correct_path(i).length for i in range(len(phantom.targets)))
        tip_len = (prm.tip_links + 1) * prm.tip_link_length
        self._shaft = shaft_lengths(prm, longest + 10.0 - tip_len)
        self.n_shaft = len(self._shaft)
        self.wire_length = float(self._shaft.sum()) + tip_len
        self.model = mujoco.MjModel.from_xml_string(self._xml())
        self.data = mujoco.MjData(self.model)
        m = self.model
        insert = mujoco.mj_name2id(m, _JOINT, "insert")
        self._insert_qpos = int(m.jnt_qposadr[insert])
        self._insert_dof = int(m.jnt_dofadr[insert])
        tips = [mujoco.mj_name2id(m, _JOINT, f"tip{i}") for i in range(prm.tip_links)]
        self._tip_qpos = m.jnt_qposadr[tips]
        self._tip_rest = tip_rest(prm)
        self._tip_span = prm.tip_links * prm.tip_link_length  # the bent part's length
        # the wire's points: each link's proximal end (the roll segment's lies on the last
        # shaft link's body, which carries both), then the tip's end
        body = [mujoco.mj_name2id(m, _BODY, f"link{i}") for i in range(self._n_bodies)]
        n, Lt = self.n_shaft, prm.tip_link_length
        self._pt_body = np.array([*body[:n], body[n - 1], *body[n:], body[-1]])
        self._pt_offset = np.zeros(len(self._pt_body))
        self._pt_offset[n] = self._shaft[-1]
        self._pt_offset[-1] = Lt
        self._state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._torsion = self._build_torsion() if prm.torsion == "elastic" else None
        self._rotation = self.tip_roll = self._time = 0.0
        self.refined_steps = 0  # steps rerun at finer substeps (max_refinements)
        self.held_steps = 0  # PyBullet's wall hold has no counterpart here: always 0
        self._last_tip = np.zeros(2)
        self._bad = False
        self.last_physics_seconds = 0.0

    # ------------------------------------------------------------------ the model
    @property
    def _n_bodies(self) -> int:
        return self.n_shaft + self.params.tip_links

    def _link_lengths(self) -> np.ndarray:
        """Every link proximal first: the shaft, the roll segment, the bent links."""
        k, Lt = self.params.tip_links, self.params.tip_link_length
        return np.append(self._shaft, [Lt] * (k + 1))

    def _joint_stiffness(self) -> tuple[list[float], list[float]]:
        """k = EI / L of each shaft hinge (the joint at the proximal end of shaft link i ≥ 1)
        and of each tip hinge, the shaft's graded by the distance to the roll segment."""
        prm = self.params
        behind = np.cumsum(self._shaft[::-1])[::-1][1:]  # joint i + 1 to the roll segment
        span = 0.5 * (self._shaft[:-1] + self._shaft[1:])
        shaft = [
            (prm.distal_ei if b < prm.distal_length else prm.shaft_ei) / s
            for b, s in zip(behind, span, strict=True)
        ]
        tip = [prm.tip_ei / prm.tip_link_length] * prm.tip_links
        return shaft, tip

    def _xml(self) -> str:
        prm, tree = self.params, self.phantom
        u = np.asarray(tree.outset_direction, float)
        heading = float(np.arctan2(u[1], u[0]))
        z = 0.5 * tree.depth
        base = np.array([*tree.nodes[tree.outset], z]) - np.array([*u, 0.0]) * self.wire_length
        r, L = prm.wire_radius, prm.link_length
        shaft_k, tip_k = self._joint_stiffness()
        mass_per_mm = prm.link_mass / L
        lengths = self._link_lengths()

        def capsule(length: float, x0: float = 0.0, tip: bool = False) -> str:
            mass = prm.tip_link_mass if tip and prm.tip_link_mass > 0 else mass_per_mm * length
            return (
                f'<geom type="capsule" size="{r}" fromto="{x0} 0 0 {x0 + length} 0 0" '
                f'mass="{mass:.6g}"/>'
            )

        bodies, closing = [], []
        n, Lt = self.n_shaft, prm.tip_link_length
        for i in range(self._n_bodies):
            if i == 0:
                head = '<body name="link0" pos="0 0 0">'
            else:
                # the first bent link follows the roll segment, welded to the last shaft link
                offset = self._shaft[-1] + Lt if i == n else lengths[i - 1]
                k, name = (shaft_k[i - 1], f"shaft{i}") if i < n else (tip_k[i - n], f"tip{i - n}")
                head = (
                    f'<body name="link{i}" pos="{offset} 0 0">'
                    f'<joint name="{name}" type="hinge" axis="0 0 1" stiffness="{k:.6g}" '
                    f'damping="{prm.joint_damping}"/>'
                )
            geoms = capsule(self._shaft[i]) if i < n else capsule(Lt, tip=True)
            if i == n - 1:
                geoms += capsule(Lt, self._shaft[-1], tip=True)
            bodies.append(head + geoms)
            closing.append("</body>")
        wire = "\n".join(bodies) + "".join(closing)
        assets, walls = self._walls_xml()
        travel = f"-20 {self.wire_length - 5.0}"
        solref = f"{prm.contact_timeconst} {prm.contact_dampratio}"
        solimp = f"{prm.contact_dmin} {prm.contact_dmax} {prm.contact_width}"
        return f"""
<mujoco model="vasctk wire in {tree.name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{0.5 / prm.substeps}" integrator="{prm.integrator}" gravity="0 0 0"
          iterations="{prm.solver_iterations}" cone="pyramidal">
    <flag refsafe="disable" autoreset="disable"/>
  </option>
  <default>
    <geom contype="1" conaffinity="0" friction="{prm.friction} 0.005 0.0001" condim="3"
          solref="{solref}" solimp="{solimp}" margin="{prm.margin}" gap="{prm.margin}"/>
    <default class="wall"><geom contype="0" conaffinity="1" rgba="0.8 0.3 0.3 1"/></default>
  </default>
  <asset>{assets}</asset>
  <worldbody>
    {walls}
    <body name="carriage" pos="{base[0]} {base[1]} {base[2]}" euler="0 0 {heading}">
      <joint name="insert" type="slide" axis="1 0 0" range="{travel}" damping="1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      {wire}
    </body>
  </worldbody>
  <actuator>
    <velocity name="robot" joint="insert" kv="{prm.robot_gain}"/>
  </actuator>
</mujoco>"""

    def _walls_xml(self) -> tuple[str, str]:
        prm, tree = self.params, self.phantom
        polylines, inside = wall_outline(
            tree, self.wire_length + 10.0, prm.wire_radius + prm.channel_clearance
        )
        pieces = wall_slabs(polylines, inside, prm.wall_thickness)
        # a little above and below the wire's plane: it never leaves it
        lo, hi = -tree.depth, 2.0 * tree.depth
        assets, geoms = [], []
        for i, quad in enumerate(pieces):
            box = _as_box(quad) if prm.walls == "box" else None
            if box is not None:
                (cx, cy), (hx, hy), angle = box
                geoms.append(
                    f'<geom class="wall" type="box" pos="{cx:.5f} {cy:.5f} {0.5 * (lo + hi)}" '
                    f'size="{hx:.5f} {hy:.5f} {0.5 * (hi - lo)}" euler="0 0 {angle:.6f}"/>'
                )
                continue
            centre = quad.mean(axis=0)
            verts = " ".join(
                f"{x - centre[0]:.5f} {y - centre[1]:.5f} {zz}" for zz in (lo, hi) for x, y in quad
            )
            assets.append(f'<mesh name="wall{i}" vertex="{verts}"/>')
            geoms.append(
                f'<geom class="wall" type="mesh" mesh="wall{i}" '
                f'pos="{centre[0]:.5f} {centre[1]:.5f} 0"/>'
            )
        return "\n".join(assets), "\n    ".join(geoms)

    def _build_torsion(self) -> TorsionChain:
        prm = self.params
        lengths = np.append(self._shaft, prm.tip_link_length)
        # the lever of a contact on each bent link: the reach of the bend off the wire's axis
        reach = np.cumsum(prm.tip_link_length * np.sin(np.cumsum(self._tip_rest)))
        # each wire body's torsion node (shaft links 0..n-1, the tip n) and lever beyond r
        self._body_node = {}
        for i in range(self._n_bodies):
            body = int(mujoco.mj_name2id(self.model, _BODY, f"link{i}"))
            tip = i - self.n_shaft
            self._body_node[body] = (min(i, self.n_shaft), float(reach[tip]) if tip >= 0 else 0.0)
        return TorsionChain(prm.torsional_rigidity / lengths, prm.torsion_kinetic_ratio)

    def _friction_torques(self) -> np.ndarray:
        """T_i = μ N_i (r + reach_i) for each torsion node, from this moment's contacts."""
        prm, m, d = self.params, self.model, self.data
        torque = np.zeros(self.n_shaft + 1)
        force = np.zeros(6)
        for c in range(d.ncon):
            geoms = d.contact[c].geom
            hit = self._body_node.get(int(m.geom_bodyid[geoms[0]])) or self._body_node.get(
                int(m.geom_bodyid[geoms[1]])
            )
            if hit is None:
                continue
            mujoco.mj_contactForce(m, d, c, force)
            node, lever = hit
            torque[node] += abs(force[0]) * (prm.wire_radius + lever)
        return prm.torsion_friction * torque

    # ------------------------------------------------------------------ control
    def _set_tip(self) -> None:
        """The tip joints' rest angles for this roll: the plate's projection of the tip,
        held straight while the tip is inside the introducer (its sheath straightens it;
        a pre-bent tip withdrawn into the narrow channel otherwise scraped both walls and
        stalled the robot)."""
        out = self.data.qpos[self._insert_qpos] / self._tip_span
        straightened = min(max(float(out), 0.0), 1.0)
        rest = self._tip_rest * (np.cos(self.tip_roll) * straightened)
        self.model.qpos_spring[self._tip_qpos] = rest

    def reset(self, start: StartState, seed: int | None = None) -> Telemetry:
        """``seed`` is not used: the simulation is deterministic for a given start (the
        env draws the start from its own seeded generator)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        # Start straight: a pre-bent tip placed in a narrow vessel would start inside the
        # wall. The springs bend it to its rest shape during the settling steps below.
        d.qpos[self._insert_qpos] = start.insertion
        self._rotation = self.tip_roll = float(start.rotation)
        if self._torsion is not None:
            self._torsion.reset(self._rotation)
        self._set_tip()
        d.ctrl[:] = 0.0
        m.opt.timestep = SETTLE_DT
        mujoco.mj_forward(m, d)
        for _ in range(SETTLE_STEPS):
            mujoco.mj_step(m, d)
        self._time = 0.0
        tel = self._telemetry(0.0)
        self._last_tip = tel.tip
        return tel

    def step(self, command: RobotCommand, duration: float) -> Telemetry:
        prm = self.params
        start = self._save_state()
        tel, substeps = step_rerun_finer(
            lambda n: self._advance(command, duration, n),
            lambda: self._restore_state(start),
            prm, command, duration, self._last_tip, unstable=lambda: self._bad,
        )  # fmt: skip
        self.refined_steps += substeps > prm.substeps
        if tel.diverged:
            # nothing of the blown-up state is reported as if it were the wire's: the step's
            # start, marked diverged (the env truncates the episode there)
            self._restore_state(start)
            tel = self._telemetry(0.0)
            tel.diverged = True
        self._last_tip = tel.tip
        return tel

    def _advance(self, command: RobotCommand, duration: float, substeps: int) -> Telemetry:
        m, d = self.model, self.data
        dt = duration / substeps
        m.opt.timestep = dt
        d.ctrl[0] = command.translation_speed
        roll_from, roll_to = self.tip_roll, None
        if self._torsion is not None:
            drive = self._rotation + command.rotation_speed * duration
            roll_to = self._torsion.step(drive, self._friction_torques())
        bad_before = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        forces = np.empty(substeps)
        t0 = time.perf_counter()
        rolls = roll_schedule(
            self._rotation, command.rotation_speed, dt, substeps, roll_from, roll_to
        )
        for i, (self._rotation, self.tip_roll) in enumerate(rolls):
            self._set_tip()
            mujoco.mj_step(m, d)
            # what resists the robot along the insertion axis: the walls' contacts (and the
            # carriage's travel limit), not the force that accelerates the wire, whose mass
            # is the contacts' (0.5 g a link, ~30 × a real wire's) and read 0.7 mN at
            # every reversal of the robot
            forces[i] = d.qfrc_constraint[self._insert_dof]
        self.last_physics_seconds = time.perf_counter() - t0  # make bench's profile
        self._bad = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number) > bad_before
        self._time += duration
        return self._telemetry(float(np.mean(np.abs(forces))) * N_PER_UNIT)

    def _save_state(self) -> tuple:
        m, d = self.model, self.data
        state = np.empty(mujoco.mj_stateSize(m, self._state_spec))
        mujoco.mj_getState(m, d, state, self._state_spec)
        return (
            state,
            d.qacc_warmstart.copy(),
            (self._rotation, self.tip_roll, self._time),
            copy.deepcopy(self._torsion),
        )

    def _restore_state(self, saved: tuple) -> None:
        state, warm, (self._rotation, self.tip_roll, self._time), torsion = saved
        mujoco.mj_setState(self.model, self.data, state, self._state_spec)
        self.data.qacc_warmstart[:] = warm
        self._torsion = copy.deepcopy(torsion)
        self._set_tip()
        mujoco.mj_forward(self.model, self.data)

    def _telemetry(self, force: float) -> Telemetry:
        d = self.data
        # mj_step leaves the body poses of its step's start: bring them to this qpos
        mujoco.mj_kinematics(self.model, d)
        xmat = d.xmat[self._pt_body].reshape(-1, 3, 3)
        axis = xmat[:, :, 0]  # each link's own x: along the wire
        pts = d.xpos[self._pt_body] + axis * self._pt_offset[:, None]
        seg = np.diff(pts, axis=0)
        seg /= np.linalg.norm(seg, axis=1, keepdims=True) + 1e-12
        cosang = np.clip(np.sum(seg[1:] * seg[:-1], axis=1), -1.0, 1.0)
        tip_axis = axis[-1, :2]
        return Telemetry(
            tip=pts[-1, :2].copy(),
            tip_direction=tip_axis / (np.linalg.norm(tip_axis) + 1e-12),
            wire_points=pts[:, :2].copy(),
            force=force,
            insertion=float(d.qpos[self._insert_qpos]),
            rotation=float(self._rotation),
            time=self._time,
            bend_angles=np.arccos(cosang),
        )

    def close(self) -> None:
        self.model = self.data = None


_JOINT = mujoco.mjtObj.mjOBJ_JOINT
_BODY = mujoco.mjtObj.mjOBJ_BODY


def _as_box(piece: np.ndarray) -> tuple[tuple[float, float], tuple[float, float], float] | None:
    """A slab behind one outline segment (its first edge the face on the lumen, the far
    corners behind it) as a box: that face, as deep as the slab's shallower end. The mitres
    at its ends are dropped: MuJoCo's box-capsule contact is exact, where a wire pressed
    deep into a thin convex hull went through it (16 mm beyond the lumen with every piece
    a mesh). None for a piece that is no slab (a wedge core or a corner's filler), which is
    collided as its convex hull."""
    if len(piece) != 4:
        return None
    a, b, c, e = piece
    face = b - a
    length = float(np.linalg.norm(face))
    if length < 1e-6:
        return None
    u = face / length
    n = np.array([-u[1], u[0]])
    if np.dot(e - a, n) < 0:
        n = -n
    depth = min(float(np.dot(e - a, n)), float(np.dot(c - b, n)))
    # a slab's far corners lie behind its face; a filler's second corner is off its first edge
    if depth <= 1e-3 or np.dot(e - a, n) < 0.5 * np.linalg.norm(e - a):
        return None
    centre = a + 0.5 * face + 0.5 * depth * n
    angle = float(np.arctan2(u[1], u[0]))
    return (float(centre[0]), float(centre[1])), (0.5 * length, 0.5 * depth), angle
