"""Turn a :class:`~armdyn.experiments.scenario.Scenario` into what the simulator runs: the robot,
the controller (with the model it believes), the reference trajectory, the simulation settings
and the plant specification.

The reference starts at rest at the initial pose FK(q0); each segment starts where the previous
one ends. The payload is in the plant only (:class:`armdyn.sim.PlantSpec`); the controller keeps
the robot's own model, so the payload is a disturbance it does not know (thesis §5.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

import armdyn
from armdyn.control import TaskSpaceIDConfig, TaskSpaceInverseDynamics
from armdyn.errors import ScenarioError
from armdyn.experiments.scenario import (CircleSpec, HoldSpec, LineSpec, RotationSpec, Scenario,
                                         SegmentSpec, next_circle)
from armdyn.kinematics import rotations as rot
from armdyn.robot import Robot
from armdyn.sim import PlantSpec, SimSettings
from armdyn.trajectory import Circle, Hold, LineSegment, TaskSequence, Trapezoidal, timing_law
from armdyn.trajectory.base import TaskTrajectory

FloatArray = NDArray[np.float64]

__all__ = ["Built", "build", "build_controller", "build_reference", "rotation_of"]


@dataclass
class Built:
    """Everything one run needs.

    Attributes:
        scenario: what it was built from.
        robot: the robot (plant and controller model).
        controller: the controller.
        reference: the task-space reference (a :class:`~armdyn.trajectory.TaskSequence`).
        settings, plant: for :func:`armdyn.sim.simulate`.
        q0: (n,) initial joint configuration [rad].
        segment_times: name -> (start, end) [s] of every phase of the reference.
    """

    scenario: Scenario
    robot: Robot
    controller: TaskSpaceInverseDynamics
    reference: TaskSequence
    settings: SimSettings
    plant: PlantSpec
    q0: FloatArray
    segment_times: dict[str, tuple[float, float]]


def rotation_of(spec: RotationSpec) -> FloatArray:
    """(3, 3) rotation matrix of a rotation spec."""
    if spec.matrix is not None:
        return np.array(spec.matrix, dtype=np.float64)
    assert spec.euler is not None
    return rot.euler_to_rotation(np.array(spec.euler), spec.sequence)


def _law(name: str, blend: float | None, duration: float = 1.0):  # type: ignore[no-untyped-def]
    if name == "trapezoidal":
        return Trapezoidal(duration, 0.25 if blend is None else blend)
    return timing_law(name, duration)


def _circle(spec: CircleSpec, R: FloatArray) -> Circle:
    kw: dict[str, object] = dict(normal=spec.normal, start_angle=spec.start_angle,
                                 direction=spec.direction, arc=spec.arc, rotation=R)
    if spec.peak_speed is not None:
        if spec.law == "trapezoidal":
            template = _law(spec.law, spec.blend)
            L = spec.radius * spec.arc
            law = template.with_duration(L * template.velocity_factor / spec.peak_speed)
            return Circle(spec.center, spec.radius, law=law, **kw)  # type: ignore[arg-type]
        return Circle(spec.center, spec.radius, law=spec.law, peak_speed=spec.peak_speed, **kw)  # type: ignore[arg-type]
    assert spec.duration is not None
    return Circle(spec.center, spec.radius, law=_law(spec.law, spec.blend, spec.duration), **kw)  # type: ignore[arg-type]


def _line(spec: LineSpec, p0: FloatArray, R0: FloatArray, p1: FloatArray, R1: FloatArray) -> LineSegment:
    if spec.duration is not None:
        law = _law(spec.law, spec.blend, spec.duration)
        return LineSegment(p0, R0, p1, R1, law=law, orientation=spec.orientation)
    law_kind = spec.law if spec.law != "trapezoidal" or spec.blend is None else _law(spec.law, spec.blend)
    return LineSegment(p0, R0, p1, R1, v_max=spec.v_max, a_max=spec.a_max,
                       omega_max=spec.omega_max, alpha_max=spec.alpha_max, law=law_kind,  # type: ignore[arg-type]
                       orientation=spec.orientation)


def build_reference(segments: tuple[SegmentSpec, ...], T_start: FloatArray) -> TaskSequence:
    """The reference from the segment specs, starting at rest at ``T_start`` (4, 4).

    Raises:
        ScenarioError: a segment that cannot be built (naming it), e.g. a circle that does not
            start where the previous segment ends, or a line with limits that does not move.
    """
    p, R = T_start[:3, 3].copy(), T_start[:3, :3].copy()
    p_start, R_start = p.copy(), R.copy()
    built: list[tuple[str, TaskTrajectory]] = []
    circles: dict[int, Circle] = {}
    for i, s in enumerate(segments):
        where = f"trajectory.segments[{i}] ({s.name})"
        try:
            if isinstance(s, HoldSpec):
                seg: TaskTrajectory = Hold.at(p, R, s.duration)
            elif isinstance(s, LineSpec):
                if s.to == "next":
                    j = next_circle(segments, i)
                    assert j is not None
                    nxt = segments[j]
                    assert isinstance(nxt, CircleSpec)
                    R_c = R if nxt.rotation is None else rotation_of(nxt.rotation)
                    circles[j] = _circle(nxt, R_c)
                    p1, R1 = circles[j].start_position, R_c
                elif s.to == "start":
                    p1, R1 = p_start, R_start
                else:
                    p1 = np.array(s.to, dtype=np.float64)
                    R1 = R if s.rotation is None else rotation_of(s.rotation)
                seg = _line(s, p, R, p1, R1)
            else:
                R_c = R if s.rotation is None else rotation_of(s.rotation)
                seg = circles.get(i) or _circle(s, R_c)
                gap = float(np.linalg.norm(seg.start_position - p))
                turn = rot.geodesic_angle(R, R_c)
                if gap > 1e-6 or turn > 1e-6:
                    raise ScenarioError(
                        f"the circle starts {gap * 1e3:.3g} mm / {math.degrees(turn):.3g} deg "
                        f"away from where the previous segment ends; put a line with to: next "
                        f"before it")
        except ScenarioError as exc:
            msg = str(exc)
            raise ScenarioError(msg if msg.startswith(where) else f"{where}: {msg}") from exc
        except ValueError as exc:
            raise ScenarioError(f"{where}: {exc}") from exc
        end = seg.sample(seg.duration)
        p, R = end.position, end.rotation
        built.append((s.name, seg))
    try:
        return TaskSequence(built, tolerance=1e-6)
    except ValueError as exc:
        raise ScenarioError(f"trajectory: {exc}") from exc


def build_controller(robot: Robot, scenario: Scenario) -> TaskSpaceInverseDynamics:
    """The scenario's controller over the robot's own model (no payload)."""
    c = scenario.controller
    if c.type != "task_space_inverse_dynamics":
        # a controller of the registry (armdyn.control.CONTROLLERS) from its own options
        from armdyn.control import CONTROLLERS
        from armdyn.errors import ControlError
        opts = dict(c.options)
        if c.type == "adaptive_task_space_id":
            opts = {"kp_position": c.kp_position, "kd_position": c.kd_position,
                    "kp_orientation": c.kp_orientation, "kd_orientation": c.kd_orientation,
                    "inverse": c.inverse, "orientation_error": c.orientation_error,
                    "euler_sequence": c.euler_sequence, "saturate": c.saturate,
                    # the loop's latency, rounded to physics steps as the simulator does
                    "latency_s": round(scenario.delay_s * scenario.physics_hz)
                    / scenario.physics_hz, **opts}
        try:
            return CONTROLLERS[c.type].from_options(robot, opts)  # type: ignore[no-any-return]
        except ControlError as exc:
            raise ScenarioError(f"{scenario.source}: controller: {exc}") from exc
    cfg = TaskSpaceIDConfig(
        kp_position=c.kp_position, kd_position=c.kd_position,
        kp_orientation=c.kp_orientation, kd_orientation=c.kd_orientation,
        inverse=c.inverse,  # type: ignore[arg-type]
        orientation_error=c.orientation_error,  # type: ignore[arg-type]
        euler_sequence=c.euler_sequence, dls_epsilon=c.dls_epsilon,
        dls_lambda_max=c.dls_lambda_max, saturate=c.saturate,
    )
    return TaskSpaceInverseDynamics(robot, cfg)


def payload_schedule(scenario: Scenario, reference: TaskSequence) -> tuple[tuple[float, float], ...] | None:
    """((t_attach, t_release), ...) [s] from ``payload.attached_during`` (None: always)."""
    names = scenario.payload.attached_during
    if names is None:
        return None
    wanted = set(names)
    intervals: list[list[float]] = []
    for ph in reference.phases:
        base = ph.name.split(":")[0] if ph.dwell else ph.name
        if base in wanted:
            if intervals and abs(intervals[-1][1] - ph.start) < 1e-12:
                intervals[-1][1] = ph.end
            else:
                intervals.append([ph.start, ph.end])
    return tuple((a, b) for a, b in intervals)


def build(scenario: Scenario, robot: Robot | None = None) -> Built:
    """Robot, controller, reference, settings and plant of ``scenario``.

    Raises:
        ScenarioError: a robot that cannot be loaded, q0 of the wrong length or outside the
            joint limits, a segment that cannot be built, rates that do not divide.
    """
    if robot is None:
        try:
            robot = armdyn.load_robot(scenario.robot)
        except ValueError as exc:
            raise ScenarioError(f"{scenario.source}: robot: {exc}") from exc
    if len(scenario.q0) != robot.dof:
        raise ScenarioError(f"{scenario.source}: initial.q: expected {robot.dof} numbers for "
                            f"{robot.name}, got {len(scenario.q0)}")
    q0 = np.array(scenario.q0, dtype=np.float64)
    if scenario.joint_limits:
        lo, hi = robot.model.lower, robot.model.upper
        bad = np.flatnonzero((q0 < lo) | (q0 > hi))
        if bad.size:
            i = int(bad[0])
            raise ScenarioError(f"{scenario.source}: initial.q[{i}]: {q0[i]:.6g} rad is outside "
                                f"the joint limits [{lo[i]:.6g}, {hi[i]:.6g}]")
    try:
        reference = build_reference(scenario.segments, robot.forward_kinematics(q0))
    except ScenarioError as exc:
        raise ScenarioError(f"{scenario.source}: {exc}") from exc
    controller = build_controller(robot, scenario)
    total = scenario.total_s if scenario.total_s is not None else reference.duration + scenario.settle_s
    s = scenario
    try:
        settings = SimSettings(
            duration_s=total, physics_rate_hz=s.physics_hz, control_rate_hz=s.control_hz,
            integrator=s.integrator,  # type: ignore[arg-type]
            delay_s=s.delay_s, jitter_s=s.jitter_s,
            encoder_counts_per_motor_turn=s.sensors.encoder_counts_per_motor_turn,
            position_noise_std=s.sensors.position_noise_std,
            velocity_noise_std=s.sensors.velocity_noise_std,
            velocity_from=s.sensors.velocity_from,  # type: ignore[arg-type]
            saturate=s.controller.saturate, joint_limits=s.joint_limits, seed=s.seed,
            max_position_error_m=s.stability.max_position_error_m,
            max_joint_velocity_factor=s.stability.max_joint_velocity_factor,
            max_torque_factor=s.stability.max_torque_factor,
            ft_sensor=s.ft_sensor,
        )
        plant = PlantSpec(
            payload_kg=s.payload.mass_kg, payload_com_m=s.payload.com_m,
            payload_schedule=payload_schedule(s, reference),
            friction=s.plant.friction,  # type: ignore[arg-type]
            viscous=s.plant.viscous, coulomb=s.plant.coulomb,
            mass_scale=s.plant.mass_scale, armature=s.plant.armature,
            external_wrench=s.external_wrench,
        )
    except ScenarioError as exc:
        raise ScenarioError(f"{scenario.source}: {exc}") from exc
    times = {ph.name: (ph.start, ph.end) for ph in reference.phases}
    return Built(scenario=scenario, robot=robot, controller=controller, reference=reference,
                 settings=settings, plant=plant, q0=q0, segment_times=times)
