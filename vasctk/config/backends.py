"""Schemas of the backends' own settings: the simulated wire (``backend.wire``), the serial
robot (``backend=serial``) and its emulator (``vasctk robot emulate``). Plain dataclasses,
importing no implementation, so composing a config loads neither PyBullet nor the robot's
serial and camera stack."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from .fields import (
    AT_LEAST_1,
    NON_NEGATIVE,
    OPEN_FRACTION,
    POSITIVE,
    choices,
    ranged,
)


class BackendOptions:
    """What the env, the trainer and the commands ask of the ``backend`` group's config,
    each backend answering for itself, so none of them tests the backend's name. ``build``
    imports its implementation when called: the config stays a leaf."""

    def one_robot(self) -> bool:
        """One physical robot: one connection and one wire, so collect in one process and
        evaluate apart from training."""
        return False

    def calibrated_phantom(self) -> bool:
        """The plate is the backend's own (a real robot's calibration), whatever ``phantom``
        says."""
        return False

    def calibrated_plate(self) -> str | None:
        """The name of the plate the backend's calibration was made on, which labels the
        run's episodes and metrics; None for a backend without a calibration (or one not
        found yet: building the backend says so)."""
        return None

    def simulated_wire(self) -> WireParams | MujocoWireParams | None:
        """The simulated wire's parameters, for a backend that simulates one."""
        return None

    def unsafe_force(self) -> float:
        """The robot-wire force (N) above which a step is unsafe when ``env.force_threshold``
        is not set: PyBullet's wire reads at most 6e-4 N against the walls and 7-13e-4 N with
        its tip jammed; a real robot's force sensor starts from the same value."""
        return 7e-4

    def camera_source(self) -> str:
        """The camera that watches the plate, for a backend that has one."""
        return ""

    def calibration_folder(self) -> str | None:
        """The camera calibration the backend sees the plate through (a recording keeps
        it); None for a backend without one."""
        return None


@choices
@dataclass
class WireParams:
    """Guidewire and solver parameters (mm, g, s; torques in g·mm²/s²)."""

    link_length: float = ranged(4.0, POSITIVE)  # shaft links
    # Shaft links further than distal_length behind the tip: this long (0: link_length, the
    # uniform shaft of 2026-12-12 to 2026-12-18, `backend/wire=uniform`). Bullet's joint motors cost
    # O(n²) in the links, so fewer, longer links behind the floppy distal segment step
    # 1.44x faster (`make bench` env) with the expert's reach and the learners' success
    # kept; 8 mm and more lost fig8 and the Y forks (docs/physics.md, "Longer links behind
    # the distal segment").
    proximal_link_length: float = 6.0
    tip_link_length: float = ranged(1.5, POSITIVE)  # the rolling segment and the pre-bent links
    wire_radius: float = ranged(0.45, POSITIVE)  # 0.035 inch wire
    n_links: int = 0  # 0: long enough for every target of the phantom
    tip_angle_deg: float = 45.0
    tip_links: int = ranged(2, AT_LEAST_1)  # pre-bent joints at the distal end
    link_mass: float = ranged(0.5, POSITIVE)
    bend_max_torque: float = 1.0e5
    bend_position_gain: float = ranged(0.5, OPEN_FRACTION)
    bend_velocity_gain: float = 1.0
    tip_max_torque: float = 1.0e4
    # Real wires are graded: a floppy distal segment (a few cm) ahead of the stiff body. The
    # shaft joints within this many mm of the tip straighten with distal_position_gain; with
    # a uniformly stiff shaft the tip steered but the shaft went straight on (docs/physics.md).
    distal_length: float = ranged(30.0, NON_NEGATIVE)
    distal_position_gain: float = ranged(0.015, OPEN_FRACTION)
    friction: float = ranged(0.1, NON_NEGATIVE)
    # 0.5 N: the robot stalls rather than push the tip through a wall
    robot_max_force: float = 5.0e5
    # 8 (62 ms steps) made a jammed wire explode in tortuous vessels
    substeps: int = ranged(12, AT_LEAST_1)
    solver_iterations: int = ranged(10, AT_LEAST_1)
    # Bullet's contact error reduction per step (its contactERP); None keeps Bullet's own.
    # 0.5 cut the standard wire's wall penetration under random actions 3x on sharp-cornered
    # masks but cost fig8 expert episodes and the angled wire's side branches, so it is not
    # the default (docs/physics.md, "Contact softness").
    contact_erp: float | None = ranged(None, OPEN_FRACTION)
    # The plate lies flat and the wire floats in the fluid-filled channel; gravity on the
    # light tip links, against the planar shaft, made the tip whip when rolled.
    gravity: float = 0.0
    linear_damping: float = 0.5
    angular_damping: float = 0.5
    channel_clearance: float = 0.3  # introducer: half-width = wire radius + clearance
    divergence_mm: float = 15.0  # a tip jump beyond the commanded travel + this = blow-up
    # A step that blows up is rerun from its start with twice the substeps, up to this many
    # times (0: the episode ends at the first blow-up). The solver flings a wire pressed
    # hard into a wall when its time step is too coarse for that moment; finer steps only
    # there cost nothing while the wire moves freely (docs/physics.md, "Steps rerun finer").
    max_refinements: int = ranged(2, NON_NEGATIVE)
    # The robot is held at a wall (docs/physics.md, "Walls that hold"): a step that takes a
    # wire point further beyond the lumen than this (mm, and further than it was) is rerun
    # with the robot's push held, then with the robot still, and the attempt that crosses
    # least is kept. Bullet's contacts yield to a chain pushed from its end: without this a
    # jammed wire pushed on went 27 mm through a wall on sharp-cornered masks (1.26 with
    # 0.2). None (the default): Bullet's contacts alone. Not the default yet: at 0.2 the
    # short fork_state learner reached 33-80 % against 70-97 % without it.
    wall_limit_mm: float | None = ranged(None, NON_NEGATIVE)
    # How the robot's rotation reaches the tip. rigid: 1:1, the distal roll joint follows the
    # robot's angle (a perfectly torque-responsive wire). elastic: through the shaft, link by
    # link, held back by the walls' friction (physics/torsion.py): the tip lags in a curved
    # vessel and whips when a pinned link breaks free (docs/physics.md, "Torque").
    torsion: Literal["rigid", "elastic"] = "rigid"
    # GJ (g·mm³/s²): a link of length L has stiffness GJ/L
    torsional_rigidity: float = ranged(1.0e4, POSITIVE)
    # μ of a link rolling against a wall: T = μ N (r + reach)
    torsion_friction: float = ranged(0.3, NON_NEGATIVE)
    # sliding friction / sticking friction (whip)
    torsion_kinetic_ratio: float = ranged(0.6, OPEN_FRACTION)
    # How a rolled pre-bent tip bends. rolled: a 3-D tip on a roll joint, flattened by the
    # floor and ceiling (its heading jumps where the flattening flips sides). planar: the
    # tip's bend joints lie in the plate and rest at (tip_angle / tip_links) cos(roll), the
    # plate's projection of the rolled tip, so its heading follows the roll smoothly.
    tip_model: Literal["rolled", "planar"] = "rolled"
    # Where the pre-bend sits. arc: spread evenly over the tip_links joints (a curved tip).
    # angled: all of it at the first bent joint and straight links beyond (an angled tip,
    # "hockey stick"), whose reach across the lumen grows with the length of the straight part.
    tip_shape: Literal["arc", "angled"] = "arc"
    # angled: the gain that keeps the straight links straight. At 0.1-0.2 (below the bend's
    # 0.5) they give under the wall's load and the tip no longer springs into an ostium
    # (docs/physics.md); softer only for experiments.
    tip_straight_gain: float = 0.5
    # slab: a solid box behind each wall segment | mesh: bare triangles
    walls: Literal["slab", "mesh"] = "slab"
    # mm, of each slab at most (less where another lumen is near)
    wall_thickness: float = ranged(2.5, POSITIVE)


@choices
@dataclass
class MujocoWireParams:
    """The wire in MuJoCo (``backend=mujoco``; mm, g, s; torques in g·mm²/s²).

    A planar chain of capsules joined by hinges about the plate normal. Each hinge is an
    elastic joint (``stiffness`` k = EI / L towards its rest angle) integrated implicitly by
    MuJoCo's ``discrete`` integrator, so a stiff shaft costs no finer time step, where
    PyBullet's joint motors each add a constraint row per substep."""

    link_length: float = ranged(4.0, POSITIVE)  # shaft links within distal_length of the tip
    proximal_link_length: float = 6.0  # shaft links behind them (0: link_length)
    # the roll segment and the pre-bent links: 2 mm (a 4 mm straight part beyond the bend,
    # reaching 3.3 mm across the lumen); 3 mm wedged the tip across fig8's narrowing trunk
    # (0 of 8 expert episodes, 2 at 2 mm) and reached 17 of 24 anatomy pairs (21 at 2 mm)
    tip_link_length: float = ranged(2.0, POSITIVE)
    wire_radius: float = ranged(0.45, POSITIVE)  # 0.035 inch wire
    # The tip: tip_links joints at the distal end, pre-bent by tip_angle_deg in all. angled:
    # the whole bend at the first of them and straight links beyond (a "hockey stick", whose
    # reach across the lumen holds it pressed to the wall, so it springs into an ostium it
    # passes); arc: the bend spread evenly over them (a curved tip). The robot's roll sets
    # the bend in the plate to tip_angle × cos(roll): one roll points it left, right or
    # straight ahead.
    tip_shape: Literal["angled", "arc"] = "angled"
    tip_angle_deg: float = 55.0
    tip_links: int = ranged(3, AT_LEAST_1)
    # Bending stiffness EI (g·mm³/s²) of the shaft, of its floppy distal segment (the
    # distal_length mm behind the tip) and of the tip's joints; a joint between links of
    # length L gets k = EI / L. Graded like a real wire: the distal segment follows the
    # tip into a branch while the body behind it pushes.
    # (a tip stiffer than the distal segment, 6e4, curled the distal shaft behind it against
    # the walls: 19 of 24 anatomy pairs against 23 at 2e4). A stiffer shaft cannot be pushed
    # round tight bends: at 4e5 the expert passed none of a hairpin, 5 mm S-bends, a siphon
    # and a 90° side branch drawn as masks (4 episodes each; 2e5: some; 5e4: all).
    shaft_ei: float = 5.0e4
    distal_ei: float = 1.0e4
    tip_ei: float = 1.0e4
    distal_length: float = ranged(30.0, NON_NEGATIVE)
    # Damping of each hinge (g·mm²/s per rad): the wire moves quasi-statically at the
    # robot's speeds.
    joint_damping: float = 200.0
    # g per link of link_length (the same mass a mm). Lighter links sank into the walls: at
    # 0.1 the expert took wire points 2 mm beyond the lumen in side branches (0.04 at 0.5)
    link_mass: float = ranged(0.5, POSITIVE)
    # g per tip link (the roll segment and the bent links; 0: the shaft's mass a mm). The
    # roll swings the tip against a wall with its joints' full torque, and a light tip sank
    # into it: 0.93 mm beyond the lumen on sharp-cornered masks at 0.25 g, 0 at 1 g
    tip_link_mass: float = 1.0
    friction: float = ranged(0.1, NON_NEGATIVE)  # wire on wall
    # The robot's insertion: a velocity servo, force = robot_gain × (commanded − actual
    # speed), like a DC motor's torque-speed line: at the discrete actions' 4 mm/s it stalls
    # at 1000 × 4 = 4000 g·mm/s² (4 mN) rather than push a jammed tip through a wall, and a
    # free wire runs 2-3 % slow. At 500 (a 2 mN stall) the expert stalled in fig8's tortuous
    # trunk (0 of 8). MuJoCo integrates the servo implicitly only while its force is not
    # clamped: a stiffer servo clamped at 2 mN chattered between its limits at 25 ms steps.
    robot_gain: float = 1000.0
    # time steps per action (0.5 s / 30 = 17 ms). At 20 the robot's push moved a wire point
    # past a sharp corner's wall within one step before its contact held it (0.31 mm beyond
    # the lumen, the expert on sharp-cornered masks; 0.15 at 30 and 40)
    substeps: int = ranged(30, AT_LEAST_1)
    # discrete | implicitfast (MuJoCo's names)
    integrator: Literal["discrete", "implicitfast"] = "discrete"
    # Contact softness: MuJoCo's solref (time constant s, damping ratio) and solimp (dmin,
    # dmax, width mm). The time constant is not clamped to twice the time step (refsafe
    # off), so the walls stay stiff at coarse steps.
    contact_timeconst: float = 0.01
    contact_dampratio: float = 1.0
    contact_dmin: float = 0.95
    # at 0.999 the robot pushed a shaft joint 0.48 mm beyond the lumen at the outside of a
    # sharp bend (the expert on sharp-cornered masks; 0.17 mm at 0.9999, its reach kept)
    contact_dmax: float = 0.9999
    contact_width: float = 0.01
    # Contacts are found this far (mm) before the surfaces touch, and act only once they
    # touch (MuJoCo's margin and gap: margin alone made the wire as thick as the margin, and
    # it jammed in the introducer)
    margin: float = 0.1
    solver_iterations: int = ranged(50, AT_LEAST_1)
    # box: a box behind each wall segment | mesh: the slabs' convex hulls
    walls: Literal["box", "mesh"] = "box"
    # mm, of each wall piece at most (less where a lumen is near)
    wall_thickness: float = ranged(2.5, POSITIVE)
    # The introducer's half-width is the wire's radius + this. At PyBullet's 0.3 the outline's
    # raster left 0.1-0.2 mm each side and the shaft jammed in it on fig1 (stalled at 15 mm)
    channel_clearance: float = 0.6
    n_links: int = 0  # 0: long enough for every target of the phantom
    # How the robot's rotation reaches the tip: rigid (1:1) or elastic (through the shaft,
    # held back by the walls' friction, physics/torsion.py), as in backend=pybullet
    torsion: Literal["rigid", "elastic"] = "rigid"
    torsional_rigidity: float = ranged(1.0e4, POSITIVE)
    torsion_friction: float = ranged(0.3, NON_NEGATIVE)
    torsion_kinetic_ratio: float = ranged(0.6, OPEN_FRACTION)
    divergence_mm: float = 15.0  # a tip jump beyond the commanded travel + this = blow-up
    # a step that blows up is rerun with twice the substeps
    max_refinements: int = ranged(2, NON_NEGATIVE)


@dataclass
class SerialBackendConfig(BackendOptions):
    """``backend=serial``. ``port``: a device (``/dev/ttyUSB0``) or a pyserial URL;
    ``camera``: a device index, video file or stream URL; ``calibration``: the folder
    written by ``vasctk robot calibrate``."""

    name: str = "serial"
    port: str = ""
    baud: int = 115200
    timeout_s: float = 0.25  # per reply
    retries: int = 3
    keepalive_s: float = 0.2  # PING when idle this long (the robot's watchdog is longer)
    camera: str = ""
    calibration: str = ""
    max_translation_mm_s: float = 10.0  # never sent faster than this
    max_rotation_deg_s: float = 120.0
    current_limit_ma: float = 700.0  # above: STOP at once, safe penalty, episode ends
    newton_per_ma: float = 2.0e-6  # current above idle → force on the wire (per robot)
    idle_current_ma: float = 60.0  # the motors' current with no load on the wire
    poll_s: float = 0.04  # current polling period during a move
    reset_speed_mm_s: float = 6.0
    reset_tolerance_mm: float = 1.0
    reset_timeout_s: float = 60.0
    # this many over-current stops in a row, in steps and in resets (a reset does not clear
    # a jam: only a step that moves without a stop does)
    # end the run with an error; 0: never
    max_consecutive_safety_stops: int = 5

    def one_robot(self) -> bool:
        return True

    def calibrated_phantom(self) -> bool:
        return True

    def camera_source(self) -> str:
        return self.camera

    def calibration_folder(self) -> str | None:
        return self.calibration or None

    def calibrated_plate(self) -> str | None:
        if not self.calibration:
            return None
        path = Path(self.calibration)
        path = path / "calibration.json" if path.is_dir() else path
        try:  # plain JSON, read here so that composing does not import the robot package
            plate = json.loads(path.read_text()).get("plate", "calibrated")
        except (OSError, ValueError, AttributeError):
            return None  # missing or unreadable: SerialBackend names the problem and the fix
        return str(plate)


@dataclass
class FaultConfig:
    """Faults to inject (probabilities per reply; counts of commands; 0 = off)."""

    garble: float = 0.0  # a reply has some bytes corrupted
    drop: float = 0.0  # a reply is never sent
    delay_p: float = 0.0  # a reply is sent ``delay_s`` late
    delay_s: float = 0.0
    disconnect_after: int = 0  # the link goes dead after this many commands
    overcurrent_after: int = 0  # from this motion command on, the current reads high
    # the current reads high while the wire is pushed in beyond this insertion (mm): a jam
    # at a depth, which the episode's insertion reaches and the reset, short of it, does not
    overcurrent_beyond_mm: float = 0.0
    overcurrent_ma: float = 2500.0
    # after this motion command's reply no reply goes out, but commands still run: the
    # robot-to-host line is broken while the robot hears the host (and its keep-alives)
    mute_after_moves: int = 0
    drop_replies_to: str = ""  # a command (e.g. STOP) that runs but whose replies are lost


@dataclass
class EmulatorConfig:
    """``vasctk robot emulate``. The phantom is the run's ``phantom``."""

    watchdog_s: float = 0.5  # no command (or keep-alive) for this long: motors stop
    # physics in real time, in ticks of this; 0: the simulator's own time step (0.5 s /
    # backend.wire.substeps), at which its contact forces, and so env.force_threshold and
    # the current limit, were measured: at 20 ms ticks the same jam read 10-20x the force
    tick_s: float = 0.0
    substeps: int = 1  # simulator substeps per tick
    fps: float = 20.0  # camera frames per second
    http_port: int = 0  # 0: any free port
    max_translation_mm_s: float = 20.0  # the robot's own limits (E06 beyond)
    max_rotation_deg_s: float = 360.0
    travel_mm: float = 0.0  # 0: the wire's length
    idle_current_ma: float = 60.0
    ma_per_newton: float = 5.0e5  # motor current per newton on the wire (700 mA at 1.4 mN)
    current_noise_ma: float = 5.0
    # time constant of the current reading: the first time step of a move reads up to 3.5 mN
    # (accelerating the wire); the simulator reports forces averaged over its 0.5 s step
    current_filter_s: float = 0.25
    seed: int = 0
    endpoint: str = ""  # write port, camera URL and calibration hints here (JSON)
    faults: FaultConfig = field(default_factory=FaultConfig)
