"""PyBullet backend: a chained-link guidewire driven at its proximal end by a 2-DOF robot.

The wire is one Featherstone multibody. A fixed base (the robot) carries a prismatic joint
(insertion); the shaft links follow, joined by revolute joints about the plate normal whose
position motors pull each joint back to straight. The shaft lies flat in the channel, which is
how a wire rests between the floor and ceiling of a planar phantom (and it keeps the chain within
Bullet's 128 degrees of freedom per multibody).

The distal end is three-dimensional: a roll joint about the wire's axis, then pre-bent joints.
The robot's axial rotation reaches the roll joint 1:1 (``torsion=rigid``, a torque-responsive
wire) or through the shaft, held back by the walls (``torsion=elastic``, physics/torsion.py).
Rolled, the bent tip tilts out
of the plate, the floor and ceiling flatten it, and its heading in the plane changes: that is
how the robot steers into a branch.

Units inside the simulation: mm, g, s. Forces are reported in newtons.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation
from typing_extensions import assert_never  # typing's from Python 3.11

from ._quiet import c_output_silenced

with c_output_silenced():
    import pybullet as p
    from pybullet_utils.bullet_client import BulletClient

from ..config.backends import WireParams
from ..config.validate import check_wire
from .backend import Backend, RobotCommand, StartState, Telemetry, step_rerun_finer
from .torsion import TorsionChain
from .walls import wall_mesh, wall_outline, wall_slabs
from .wire import roll_schedule, shaft_lengths, tip_rest, wrap_angle

if TYPE_CHECKING:
    from ..phantoms.tree import VesselTree

N_PER_UNIT = 1e-6  # g·mm/s² in newtons
MAX_DOF = 128  # Bullet's limit for one multibody


class PyBulletBackend(Backend):
    """Simulated wire in a phantom; deterministic for a given start and command sequence."""

    def __init__(self, phantom: VesselTree, params: WireParams | None = None) -> None:
        self.phantom = phantom
        self.params = prm = params or WireParams()
        check_wire(prm)  # a wire built in code was never composed
        longest = max(phantom.correct_path(i).length for i in range(len(phantom.targets)))
        tip_len = (prm.tip_links + 1) * prm.tip_link_length
        needed = longest + 10.0 - tip_len
        self._shaft_lengths = shaft_lengths(prm, needed)
        self.n_shaft = len(self._shaft_lengths)
        if self.n_shaft + prm.tip_links + 2 > MAX_DOF:
            raise ValueError(
                f"backend: a wire of {self.n_shaft} shaft links of {prm.link_length} mm exceeds "
                f"Bullet's {MAX_DOF} joints per body; raise backend.wire.link_length to at "
                f"least {needed / (MAX_DOF - prm.tip_links - 2):.2f} mm"
            )
        self.n_links = self.n_shaft + prm.tip_links + 1
        self.wire_length = float(self._shaft_lengths.sum()) + tip_len
        with c_output_silenced():
            self.client = BulletClient(connection_mode=p.DIRECT)
        c = self.client
        c.setGravity(0, 0, -prm.gravity)
        c.setPhysicsEngineParameter(
            numSolverIterations=prm.solver_iterations, deterministicOverlappingPairs=1
        )
        if prm.contact_erp is not None:
            c.setPhysicsEngineParameter(contactERP=prm.contact_erp)
        self._time = 0.0
        self._build_phantom()
        self._build_wire()
        self._insertion_target = 0.0
        self._rotation_target = 0.0
        self._torsion = self._build_torsion() if prm.torsion == "elastic" else None
        self.tip_roll = 0.0  # the distal roll joint's angle (unwrapped), rad
        self.refined_steps = 0  # steps rerun at finer substeps (WireParams.max_refinements)
        self.held_steps = 0  # steps rerun with the robot held at a wall (wall_limit_mm)
        self._last_beyond = 0.0  # mm beyond the lumen after the last step

    # ------------------------------------------------------------------ construction
    def _build_phantom(self) -> None:
        c, prm, tree = self.client, self.params, self.phantom
        intro_len = self.wire_length + 10.0
        polylines, inside = wall_outline(tree, intro_len, prm.wire_radius + prm.channel_clearance)
        if prm.walls == "slab":
            self.walls = self._slab_walls(wall_slabs(polylines, inside, prm.wall_thickness))
        elif prm.walls == "mesh":
            verts, tris = wall_mesh(polylines, tree.depth)
            walls = c.createCollisionShape(
                p.GEOM_MESH,
                vertices=verts.tolist(),
                indices=tris.ravel().tolist(),
                flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
            )
            self.walls = [c.createMultiBody(0, walls)]
        else:
            assert_never(prm.walls)
        w, h = tree.plate_size
        extent = max(w, h) + 2 * intro_len
        half = [extent, extent, 1.0]
        slab = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        centre = [w / 2, h / 2]
        self.floor = c.createMultiBody(0, slab, basePosition=[*centre, -1.0])
        self.ceiling = c.createMultiBody(0, slab, basePosition=[*centre, tree.depth + 1.0])
        for body in (*self.walls, self.floor, self.ceiling):
            c.changeDynamics(body, -1, lateralFriction=prm.friction)

    def _slab_walls(self, slabs: list[np.ndarray]) -> list[int]:
        # One static body per slab: PyBullet's compound shapes hold at most 16 children.
        c, depth = self.client, self.phantom.depth
        bodies = []
        for quad in slabs:
            centre = quad.mean(axis=0)
            local = quad - centre
            # a little above and below the channel, so floor and ceiling meet the walls
            verts = [[float(x), float(y), z] for z in (-depth, 2 * depth) for x, y in local]
            shape = c.createCollisionShape(p.GEOM_MESH, vertices=verts)  # convex hull
            bodies.append(c.createMultiBody(0, shape, basePosition=[*map(float, centre), 0.0]))
        return bodies

    def _build_wire(self) -> None:
        c, prm, tree = self.client, self.params, self.phantom
        u = np.array([*tree.outset_direction, 0.0])
        zw = np.array([0.0, 0.0, 1.0])
        # Base frame: local z along the insertion axis, local x along the plate normal, so a
        # bend about local x lies in the plate while the tip is not rolled.
        rot = np.stack([zw, np.cross(u, zw), u], axis=1)
        self._base_quat = [float(v) for v in Rotation.from_matrix(rot).as_quat()]  # x y z w
        height = 0.5 * tree.depth
        outset = np.array([*tree.nodes[tree.outset], height])
        # With the prismatic joint at q, the tip of the straight wire lies q mm past the outset.
        self._base_pos = outset - self.wire_length * u
        L, Lt, r = prm.link_length, prm.tip_link_length, prm.wire_radius
        capsules = {
            length: c.createCollisionShape(
                p.GEOM_CAPSULE,
                radius=r,
                height=length - 2 * r,
                collisionFramePosition=[0, 0, length / 2],
            )
            for length in map(float, set(self._shaft_lengths))
        }
        tip_capsule = c.createCollisionShape(
            p.GEOM_CAPSULE,
            radius=r,
            height=max(Lt - 2 * r, 1e-3),
            collisionFramePosition=[0, 0, Lt / 2],
        )
        n, k, n_shaft = self.n_links, prm.tip_links, self.n_shaft
        # link 0: insertion carriage; 1..n_shaft: shaft; then the roll segment and k bent links
        types = [p.JOINT_PRISMATIC, p.JOINT_FIXED] + [p.JOINT_REVOLUTE] * (n_shaft - 1)
        axes = [[0, 0, 1], [1, 0, 0]] + [[1, 0, 0]] * (n_shaft - 1)
        types += [p.JOINT_REVOLUTE] + [p.JOINT_REVOLUTE] * k
        # the roll segment turns about the wire's axis; with tip_model=planar it stays at 0
        # and the roll sets the in-plane rest angles of the bent joints instead
        axes += [[0, 0, 1]] + [[1, 0, 0]] * k
        self._lengths = np.append(self._shaft_lengths, [Lt] * (k + 1))
        masses = [1e-3, *(prm.link_mass * self._lengths / L).tolist()]  # the same mass a mm
        shapes = [-1] + [capsules[float(x)] for x in self._shaft_lengths] + [tip_capsule] * (k + 1)
        positions = [[0, 0, 0], [0, 0, 0]] + [[0, 0, float(x)] for x in self._lengths[:-1]]
        self.wire = c.createMultiBody(
            baseMass=0,
            basePosition=self._base_pos.tolist(),
            baseOrientation=self._base_quat,
            linkMasses=masses,
            linkCollisionShapeIndices=shapes,
            linkVisualShapeIndices=[-1] * len(masses),
            linkPositions=positions,
            linkOrientations=[[0, 0, 0, 1]] * len(masses),
            linkInertialFramePositions=[[0, 0, 0]] + [[0, 0, float(x) / 2] for x in self._lengths],
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * len(masses),
            linkParentIndices=list(range(len(masses))),
            linkJointTypes=types,
            linkJointAxis=axes,
        )
        self.insert_joint = 0
        self.wire_links = list(range(1, 1 + n))
        self.shaft_joints = list(range(2, 1 + n_shaft))
        self.roll_joint = 1 + n_shaft
        self.tip_joints = list(range(2 + n_shaft, 2 + n_shaft + k))
        # every joint that moves (joint 1 fixes the shaft to the carriage)
        self._all_joints = [
            self.insert_joint,
            *self.shaft_joints,
            self.roll_joint,
            *self.tip_joints,
        ]
        c.changeDynamics(self.wire, 0, localInertiaDiagonal=[1e-3, 1e-3, 1e-3])
        for j in self.wire_links:
            c.changeDynamics(
                self.wire,
                j,
                lateralFriction=prm.friction,
                linearDamping=prm.linear_damping,
                angularDamping=prm.angular_damping,
                jointLowerLimit=-np.pi,
                jointUpperLimit=np.pi,
            )
        c.changeDynamics(
            self.wire,
            self.insert_joint,
            jointLowerLimit=-20.0,
            jointUpperLimit=self.wire_length - 5.0,
        )
        # wire links never collide with each other: the chain is one elastic body
        for a in self.wire_links:
            for b in self.wire_links:
                if a < b:
                    c.setCollisionFilterPair(self.wire, self.wire, a, b, 0)
        self._tip_rest = tip_rest(prm)
        self._bend_joints = self.shaft_joints + self.tip_joints
        self._bend_rest = [0.0] * len(self.shaft_joints) + self._tip_rest.tolist()
        # shaft joint i sits (n_shaft - i) links behind the roll segment
        behind = np.cumsum(self._shaft_lengths[::-1])[::-1][1:]
        distal = behind < prm.distal_length
        self._bend_gains = [
            prm.distal_position_gain if d else prm.bend_position_gain for d in distal
        ] + _tip_gains(prm)
        self._bend_forces = [prm.bend_max_torque] * len(self.shaft_joints) + [
            prm.tip_max_torque
        ] * k

    def _build_torsion(self) -> TorsionChain:
        prm = self.params
        # one node per shaft link and one for the tip (roll segment and bent links)
        lengths = np.append(self._shaft_lengths, prm.tip_link_length)
        # a contact on tip link m twists the roll axis with the lever of the bend's reach
        bends = np.cumsum(tip_rest(prm))
        self._tip_reach = np.concatenate(([0.0], np.cumsum(prm.tip_link_length * np.sin(bends))))
        return TorsionChain(prm.torsional_rigidity / lengths, prm.torsion_kinetic_ratio)

    def _friction_torques(self) -> np.ndarray:
        """T_i = μ N_i (r + reach_i) for each torsion node, from this moment's contacts."""
        prm = self.params
        normal = np.zeros(self.n_links + 1)
        for contact in self.client.getContactPoints(bodyA=self.wire):
            if contact[3] >= 0:  # a link (the robot's base has no shape, but be sure)
                normal[contact[3]] += contact[9]
        shaft = normal[1 : 1 + self.n_shaft] * prm.wire_radius
        tip = normal[self.roll_joint :] @ (prm.wire_radius + self._tip_reach)
        return prm.torsion_friction * np.append(shaft, tip)

    # ------------------------------------------------------------------ control
    def _apply_motors(self, insert_speed: float) -> None:
        c, prm = self.client, self.params
        c.setJointMotorControl2(
            self.wire,
            self.insert_joint,
            p.VELOCITY_CONTROL,
            targetVelocity=insert_speed,
            force=prm.robot_max_force,
        )
        n = len(self._bend_joints)
        c.setJointMotorControlArray(
            self.wire,
            self._bend_joints,
            p.POSITION_CONTROL,
            targetPositions=self._bend_rest,
            positionGains=self._bend_gains,
            velocityGains=[prm.bend_velocity_gain] * n,
            forces=self._bend_forces,
        )

    def reset(self, start: StartState, seed: int | None = None) -> Telemetry:
        """``seed`` is not used: the simulation is deterministic for a given start (the
        env draws the start from its own seeded generator)."""
        c = self.client
        c.resetJointState(self.wire, self.insert_joint, start.insertion, 0.0)
        # Start straight: a pre-bent tip placed in a narrow vessel would start inside the wall.
        # The motors bend it to its rest shape during the settling steps below.
        for j in self._bend_joints:
            c.resetJointState(self.wire, j, 0.0, 0.0)
        # the roll joint's range is ±pi; the robot's rotation is unbounded, so wrap it there
        self._rotation = self.tip_roll = float(start.rotation)
        if self._torsion is not None:
            self._torsion.reset(self._rotation)
        roll_angle = 0.0 if self.params.tip_model == "planar" else wrap_angle(self._rotation)
        c.resetJointState(self.wire, self.roll_joint, roll_angle, 0.0)
        self._time = 0.0
        self._apply_motors(0.0)
        self._set_roll()
        c.setTimeStep(0.02)
        for _ in range(10):  # let the tip take its rest shape against floor, ceiling and walls
            c.stepSimulation()
        tel = self._telemetry(0.0)
        self._last_tip = tel.tip
        if self.params.wall_limit_mm is not None:
            self._last_beyond = self.phantom.beyond_the_lumen(_points(tel))
        return tel

    def _set_roll(self) -> None:
        # The distal roll joint is placed kinematically, in small increments per substep; the
        # tip's bend joints and contacts then respond dynamically. A torque-limited motor here
        # made the pinned tip wind up and snap at these time steps.
        if self.params.tip_model == "planar":
            self._set_planar_tip()
            return
        self.client.resetJointState(self.wire, self.roll_joint, wrap_angle(self.tip_roll), 0.0)

    def _set_planar_tip(self) -> None:
        """The bent joints' rest angles for this roll: the plate's projection of the tip."""
        prm, k = self.params, self.params.tip_links
        self.client.resetJointState(self.wire, self.roll_joint, 0.0, 0.0)  # held in the plate
        rest = (self._tip_rest * np.cos(self.tip_roll)).tolist()
        self._bend_rest[-k:] = rest
        self.client.setJointMotorControlArray(
            self.wire,
            self.tip_joints,
            p.POSITION_CONTROL,
            targetPositions=rest,
            positionGains=self._bend_gains[-k:],
            velocityGains=[prm.bend_velocity_gain] * k,
            forces=[prm.tip_max_torque] * k,
        )

    def step(self, command: RobotCommand, duration: float) -> Telemetry:
        prm = self.params
        needs_start = prm.max_refinements > 0 or prm.wall_limit_mm is not None
        start = self._save_state() if needs_start else None
        tel = self._refined_step(command, duration, start)
        if prm.wall_limit_mm is not None and not tel.diverged and start is not None:
            tel = self._held_at_walls(tel, command, duration, start)
        self._last_tip = tel.tip
        return tel

    def _crosses(self, beyond: float) -> bool:
        """Whether a wire point went beyond the wall limit, and further than before."""
        limit = self.params.wall_limit_mm
        return limit is not None and beyond > limit and beyond > self._last_beyond + 1e-6

    def _held_at_walls(
        self, tel: Telemetry, command: RobotCommand, duration: float, start: tuple
    ) -> Telemetry:
        """The step, or what the robot does when the wire meets a wall that does not give."""
        beyond = self.phantom.beyond_the_lumen(_points(tel))
        if not self._crosses(beyond):
            self._last_beyond = beyond
            return tel
        # Bullet's contacts yield to a chain pushed from its end, so a wire pressed into a
        # wall sinks in by a fraction of a mm a step until it is through. The robot instead
        # stops pushing (then stops turning), as one stalled by the wall's reaction would.
        # Undoing a step that crosses even then was tried: a tip loaded by its own bend could
        # then never move again (docs/physics.md, "Walls that hold").
        pushed = tel.force
        best = (beyond, self._save_state(), tel)
        for held in (RobotCommand(0.0, command.rotation_speed), RobotCommand(0.0, 0.0)):
            self._restore_state(start)
            attempt = self._refined_step(held, duration, start)
            b = self.phantom.beyond_the_lumen(_points(attempt))
            if not attempt.diverged and b < best[0]:
                best = (b, self._save_state(), attempt)
            if not self._crosses(b):
                break
        beyond, state, tel = best
        self._restore_state(state)
        self.held_steps += 1
        tel.force = max(tel.force, pushed)
        tel.extras["wall_held"] = 1.0
        self._last_beyond = beyond
        return tel

    def _refined_step(
        self, command: RobotCommand, duration: float, start: tuple | None
    ) -> Telemetry:  # start: None only with max_refinements=0 (a step never rerun)
        """The step, rerun at finer substeps from ``start`` while it blows up."""
        prm = self.params
        tel, substeps = step_rerun_finer(
            lambda n: self._advance(command, duration, n),
            lambda: self._restore_state(start) if start is not None else None,
            prm, command, duration, self._last_tip,
        )  # fmt: skip
        self.refined_steps += substeps > prm.substeps
        return tel

    def _advance(self, command: RobotCommand, duration: float, substeps: int) -> Telemetry:
        c = self.client
        dt = duration / substeps
        c.setTimeStep(dt)
        self._apply_motors(command.translation_speed)
        forces = np.empty(substeps)
        roll_from, roll_to = self.tip_roll, None
        if self._torsion is not None:
            # where the tip ends up this step, from the contacts at its start
            drive = self._rotation + command.rotation_speed * duration
            roll_to = self._torsion.step(drive, self._friction_torques())
        rolls = roll_schedule(
            self._rotation, command.rotation_speed, dt, substeps, roll_from, roll_to
        )
        for i, (self._rotation, self.tip_roll) in enumerate(rolls):
            self._set_roll()
            c.stepSimulation()
            forces[i] = c.getJointState(self.wire, self.insert_joint)[3]
        self._time += duration
        return self._telemetry(float(np.mean(np.abs(forces))) * N_PER_UNIT)

    def _save_state(self) -> tuple:
        """What a step changes: every joint's angle and speed (the walls are static, the
        wire's base fixed) and the robot's and the torsion model's own state."""
        joints = self.client.getJointStates(self.wire, self._all_joints)
        return (
            [(j[0], j[1]) for j in joints],
            (self._rotation, self.tip_roll, self._time, list(self._bend_rest)),
            copy.deepcopy(self._torsion),
        )

    def _restore_state(self, state: tuple) -> None:
        joints, (self._rotation, self.tip_roll, self._time, bend_rest), torsion = state
        for j, (q, qd) in zip(self._all_joints, joints, strict=True):
            self.client.resetJointState(self.wire, j, q, qd)
        self._bend_rest = bend_rest
        self._torsion = copy.deepcopy(torsion)

    def _telemetry(self, force: float) -> Telemetry:
        c, prm = self.client, self.params
        states = c.getLinkStates(self.wire, self.wire_links, computeForwardKinematics=1)
        origins = np.array([s[4] for s in states])  # link frames: proximal end of each link
        quats = [s[5] for s in states]
        tip_axis = np.array(c.getMatrixFromQuaternion(quats[-1])).reshape(3, 3)[:, 2]
        tip = origins[-1] + prm.tip_link_length * tip_axis
        pts = np.vstack([origins, tip])
        seg = np.diff(pts, axis=0)
        seg /= np.linalg.norm(seg, axis=1, keepdims=True)
        cosang = np.clip(np.sum(seg[1:] * seg[:-1], axis=1), -1.0, 1.0)
        ins = c.getJointState(self.wire, self.insert_joint)[0]
        rot = self._rotation
        d2 = tip_axis[:2] / (np.linalg.norm(tip_axis[:2]) + 1e-12)
        return Telemetry(
            tip=tip[:2].copy(),
            tip_direction=d2,
            wire_points=pts[:, :2].copy(),
            force=force,
            insertion=float(ins),
            rotation=float(rot),
            time=self._time,
            bend_angles=np.arccos(cosang),
        )

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None


def _tip_gains(prm: WireParams) -> list[float]:
    """Position gain of each pre-bent joint, proximal first."""
    if prm.tip_shape == "angled":
        return [prm.bend_position_gain] + [prm.tip_straight_gain] * (prm.tip_links - 1)
    return [prm.bend_position_gain] * prm.tip_links


def _points(tel: Telemetry) -> np.ndarray:
    """The wire's points, which this simulator always reports."""
    assert tel.wire_points is not None
    return tel.wire_points
