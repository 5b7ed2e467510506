"""Scenarios: every parameter of one closed-loop run, read from a YAML file and checked.

A scenario file holds the robot, the initial joint configuration, the task-space reference as a
list of segments, the controller and its gains, the rates, the latency, the payload, the plant
options, the backend and the duration. The bundled scenarios (``circle``, ``pick-place``) live in
``armdyn/experiments/scenarios/*.yaml`` and are such files; :func:`load_scenario` takes either a
bundled name or a path, applies overrides (the CLI's ``--rate``, ``--kp`` ...) and checks every
field, raising :class:`~armdyn.errors.ScenarioError` (a ValueError) that names the file and the
field.

File layout (all SI: m, rad, s, kg, Hz; see ``scenarios/circle.yaml`` for a commented example)::

    name: circle
    robot: itech                      # bundled robot name or path to a robot file
    backend: builtin                  # builtin | mujoco
    seed: 0
    initial: {q: [...]}               # joint configuration at t = 0 [rad], at rest
    trajectory:
      segments:                       # each starts where the previous one ends
        - {type: line, name: approach, to: next, duration: 1.0, law: quintic}
        - {type: hold, name: settle, duration: 0.2}
        - {type: circle, name: circle, center: [...], radius: 0.1, normal: [...],
           start_angle: 0.0, direction: ccw, law: trapezoidal, blend: 0.23, peak_speed: 0.86}
    controller: {type: task_space_inverse_dynamics, kp: 1000, kd: 50,
                 inverse: inverse, orientation_error: euler, euler_sequence: ZYZ, saturate: true}
    rates: {physics_hz: 1000, control_hz: 250, integrator: rk4}
    latency: {delay_s: 0.0, jitter_s: 0.0}
    sensors: {encoder_counts_per_motor_turn: null, position_noise_std: 0, ...}
    payload: {mass_kg: 0.0, com_m: [0, 0, 0], attached_during: null}
    plant: {friction: none, mass_scale: 1.0, armature: true}
    duration: {settle_s: 0.5}         # or {total_s: 6.0}
    metrics: {euler_sequence: ZYZ}
    stability: {max_position_error_m: 0.5, ...}
    placement: {...}                  # free-form record of how a placement was chosen

Angles may be written as numbers or as strings like ``-pi/2``. Unknown fields are errors.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import yaml

from armdyn.errors import ScenarioError

__all__ = [
    "CircleSpec",
    "ControllerSpec",
    "HoldSpec",
    "LineSpec",
    "PayloadSpec",
    "PlantOptions",
    "RotationSpec",
    "Scenario",
    "SegmentSpec",
    "SensorSpec",
    "StabilitySpec",
    "bundled_scenarios",
    "bundled_scenario_path",
    "load_scenario",
    "parse_scenario",
]

Backend = Literal["builtin", "mujoco"]
_BACKENDS = ("builtin", "mujoco")
_CONTROLLERS = ("task_space_inverse_dynamics", "adaptive_task_space_id", "impedance")
_INVERSES = ("inverse", "pinv", "dls")
_ORIENTATION_ERRORS = ("euler", "quaternion", "axis_angle")
_EULER_SEQUENCES = ("ZYZ", "XYZ", "ZYX")
_LAWS = ("linear", "cubic", "quintic", "trapezoidal")
_INTEGRATORS = ("rk4", "semi_implicit")
_FRICTION = ("none", "model", "smooth", "stick_slip")
_VELOCITY_FROM = ("true", "difference")


# ---------------------------------------------------------------------------------------------
# Typed scenario
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RotationSpec:
    """A constant orientation: Euler angles [rad] of ``sequence`` (intrinsic), or a matrix."""

    euler: tuple[float, float, float] | None = None
    sequence: str = "ZYZ"
    matrix: tuple[tuple[float, ...], ...] | None = None


@dataclass(frozen=True)
class LineSpec:
    """Straight line from the previous segment's end pose to ``to``.

    ``to`` is ``"next"`` (the next segment's start pose, e.g. a circle's), ``"start"`` (the
    initial pose FK(q0)), or a position [m] with an optional ``rotation`` (default: keep the
    current orientation). Timing: ``duration`` [s], or ``v_max`` [m/s] and ``a_max`` [m/s²]
    (and optionally ``omega_max`` [rad/s], ``alpha_max`` [rad/s²]) for the minimum time.
    """

    name: str
    to: Literal["next", "start"] | tuple[float, float, float]
    rotation: RotationSpec | None = None
    law: str = "quintic"
    blend: float | None = None
    duration: float | None = None
    v_max: float | None = None
    a_max: float | None = None
    omega_max: float | None = None
    alpha_max: float | None = None
    orientation: Literal["slerp", "euler"] = "slerp"
    type: Literal["line"] = "line"


@dataclass(frozen=True)
class HoldSpec:
    """Rest at the previous segment's end pose for ``duration`` [s]."""

    name: str
    duration: float
    type: Literal["hold"] = "hold"


@dataclass(frozen=True)
class CircleSpec:
    """Circle (or arc) at constant orientation; ``rotation`` None keeps the current one.

    Geometry: ``center`` [m], ``radius`` [m], plane ``normal``, ``start_angle`` [rad] from the
    plane's u axis (see :func:`armdyn.trajectory.plane_basis`), ``direction``, ``arc`` [rad].
    Timing: ``duration`` [s] or ``peak_speed`` [m/s] with ``law`` (and ``blend`` β for the
    trapezoidal law).
    """

    name: str
    center: tuple[float, float, float]
    radius: float
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    start_angle: float = 0.0
    direction: Literal["ccw", "cw"] = "ccw"
    arc: float = 2.0 * math.pi
    law: str = "quintic"
    blend: float | None = None
    duration: float | None = None
    peak_speed: float | None = None
    rotation: RotationSpec | None = None
    type: Literal["circle"] = "circle"


SegmentSpec = LineSpec | HoldSpec | CircleSpec


@dataclass(frozen=True)
class ControllerSpec:
    """Controller type and gains: KP [1/s²] and KD [1/s] for position and orientation."""

    type: str = "task_space_inverse_dynamics"
    kp_position: float = 1000.0
    kp_orientation: float = 1000.0
    kd_position: float = 50.0
    kd_orientation: float = 50.0
    inverse: str = "inverse"
    dls_epsilon: float = 0.01
    dls_lambda_max: float = 0.02
    orientation_error: str = "euler"
    euler_sequence: str = "ZYZ"
    saturate: bool = True
    #: the controller's own options beyond the gains (``controller.options``), parsed by the
    #: controller's config (armdyn.control: adaptive_task_space_id, impedance)
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SensorSpec:
    """Measurement model: encoder quantisation, noise [rad, rad/s], how q̇ is obtained."""

    encoder_counts_per_motor_turn: int | None = None
    position_noise_std: float = 0.0
    velocity_noise_std: float = 0.0
    velocity_from: str = "true"


@dataclass(frozen=True)
class PayloadSpec:
    """A point mass at the end frame in the plant, unknown to the controller.

    ``attached_during``: None = attached for the whole run; else the names of the segments
    during which it is carried (contiguous names merge into one attach/release interval).
    """

    mass_kg: float = 0.0
    com_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    attached_during: tuple[str, ...] | None = None


@dataclass(frozen=True)
class PlantOptions:
    """Plant-side options handed to :class:`armdyn.sim.PlantSpec`."""

    friction: str = "none"
    viscous: tuple[float, ...] | None = None
    coulomb: tuple[float, ...] | None = None
    mass_scale: float = 1.0
    armature: bool = True


@dataclass(frozen=True)
class StabilitySpec:
    """Thresholds at which the simulator calls a run diverged (the thesis's "Unstable")."""

    max_position_error_m: float = 0.5
    max_joint_velocity_factor: float = 5.0
    max_torque_factor: float = 20.0


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run, fully specified. Build it with :func:`load_scenario`."""

    name: str
    robot: str
    q0: tuple[float, ...]
    segments: tuple[SegmentSpec, ...]
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    physics_hz: float = 1000.0
    control_hz: float = 250.0
    integrator: str = "rk4"
    delay_s: float = 0.0
    jitter_s: float = 0.0
    sensors: SensorSpec = field(default_factory=SensorSpec)
    payload: PayloadSpec = field(default_factory=PayloadSpec)
    plant: PlantOptions = field(default_factory=PlantOptions)
    backend: str = "builtin"
    seed: int = 0
    total_s: float | None = None
    settle_s: float = 0.5
    metrics_euler_sequence: str = "ZYZ"
    stability: StabilitySpec = field(default_factory=StabilitySpec)
    joint_limits: bool = True
    description: str = ""
    source: str = ""
    #: armdyn.sim.wrench.ExternalWrench of the ``external_wrench:`` block (None: none)
    external_wrench: Any = None
    #: armdyn.sim.ft_sensor.FTSensorSettings of the ``ft_sensor:`` block (None: none)
    ft_sensor: Any = None

    @property
    def kp(self) -> float:
        """The position KP (the thesis uses one KP for position and orientation)."""
        return self.controller.kp_position

    @property
    def kd(self) -> float:
        """The position KD."""
        return self.controller.kd_position


# ---------------------------------------------------------------------------------------------
# Bundled scenarios
# ---------------------------------------------------------------------------------------------


def _scenario_dir() -> Path:
    return Path(str(resources.files("armdyn.experiments") / "scenarios"))


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios (``circle``, ``pick-place``, ...)."""
    d = _scenario_dir()
    return sorted(p.stem for p in d.glob("*.yaml"))


def bundled_scenario_path(name: str) -> Path:
    """Path of the bundled scenario ``name``.

    Raises:
        ScenarioError: no such bundled scenario (the message lists the valid names).
    """
    path = _scenario_dir() / f"{name}.yaml"
    if not path.is_file():
        valid = ", ".join(bundled_scenarios())
        raise ScenarioError(f"unknown scenario {name!r}: not a file and not a bundled scenario ({valid})")
    return path


# ---------------------------------------------------------------------------------------------
# Loading and overrides
# ---------------------------------------------------------------------------------------------


def load_scenario(source: str | Path, overrides: Mapping[str, object] | None = None) -> Scenario:
    """Read, override and check a scenario.

    Args:
        source: a bundled name (``"circle"``) or a path to a YAML file.
        overrides: dotted keys into the file's mapping and their new values, applied before
            checking, e.g. ``{"rates.control_hz": 100, "controller.kp": 900,
            "payload.mass_kg": 2.0}``. Missing intermediate mappings are created.

    Raises:
        ScenarioError: unreadable or invalid YAML, an unknown or ill-typed field, an
            impossible value; the message names the file and the field.
    """
    text_source = str(source)
    path = Path(text_source)
    if path.suffix.lower() in (".yaml", ".yml") or path.is_file() or "/" in text_source:
        if not path.is_file():
            raise ScenarioError(f"{text_source}: no such scenario file")
    else:
        path = bundled_scenario_path(text_source)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read the scenario file ({exc})") from exc
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{path}: invalid YAML{where}: {problem}") from exc
    return parse_scenario(raw, source=str(path), overrides=overrides,
                          default_name=path.stem)


def apply_overrides(raw: dict[str, Any], overrides: Mapping[str, object]) -> dict[str, Any]:
    """A deep copy of ``raw`` with dotted-key ``overrides`` set (see :func:`load_scenario`)."""
    out = copy.deepcopy(raw)
    for key, value in overrides.items():
        parts = key.split(".")
        node: Any = out
        for i, part in enumerate(parts[:-1]):
            nxt = node.get(part)
            if nxt is None:
                nxt = {}
                node[part] = nxt
            if not isinstance(nxt, dict):
                raise ScenarioError(f"override {key}: {'.'.join(parts[:i + 1])} is not a mapping")
            node = nxt
        node[parts[-1]] = value
    return out


def parse_scenario(raw: object, *, source: str = "<scenario>",
                   overrides: Mapping[str, object] | None = None,
                   default_name: str = "scenario") -> Scenario:
    """Check a scenario given as a mapping (the parsed YAML) and return it typed.

    Raises:
        ScenarioError: as :func:`load_scenario`.
    """
    if not isinstance(raw, dict):
        raise ScenarioError(f"{source}: a scenario file must be a mapping of fields, "
                            f"got {type(raw).__name__}")
    if overrides:
        raw = apply_overrides(raw, overrides)
    return _Parser(source).scenario(raw, default_name)


def next_circle(segments: tuple[SegmentSpec, ...], i: int) -> int | None:
    """Index of the circle that follows segment ``i`` with only holds between, else None."""
    for j in range(i + 1, len(segments)):
        if isinstance(segments[j], CircleSpec):
            return j
        if not isinstance(segments[j], HoldSpec):
            return None
    return None


class _Parser:
    """Field-by-field checks that name the file and the dotted field path."""

    def __init__(self, source: str) -> None:
        self.source = source

    # -- primitives ----------------------------------------------------------------------------

    def fail(self, where: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {where}: {msg}")

    def mapping(self, value: object, where: str, allowed: tuple[str, ...],
                required: tuple[str, ...] = ()) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a mapping, got {value!r}")
        for k in value:
            if k not in allowed:
                raise self.fail(f"{where}.{k}" if where else str(k),
                                f"unknown field; valid fields are {', '.join(allowed)}")
        for k in required:
            if k not in value:
                raise self.fail(f"{where}.{k}" if where else k, "missing field")
        return value

    def number(self, value: object, where: str, *, positive: bool = False,
               nonnegative: bool = False, maximum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, str):
                value = self._angle_string(value, where)
            else:
                raise self.fail(where, f"expected a number, got {value!r}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(where, f"must be finite, got {value!r}")
        if positive and x <= 0.0:
            raise self.fail(where, f"must be > 0, got {x:g}")
        if nonnegative and x < 0.0:
            raise self.fail(where, f"must be >= 0, got {x:g}")
        if maximum is not None and x > maximum:
            raise self.fail(where, f"must be <= {maximum:g}, got {x:g}")
        return x

    def _angle_string(self, text: str, where: str) -> float:
        """Numbers written like ``pi/2``, ``-2*pi/3`` (as in robot files)."""
        allowed = set("0123456789.+-*/ ()epi")
        if not text or not set(text) <= allowed or "**" in text:
            raise self.fail(where, f"expected a number, got {text!r}")
        try:
            return float(eval(text, {"__builtins__": {}}, {"pi": math.pi}))  # noqa: S307
        except Exception as exc:  # noqa: BLE001 - any parse failure is a bad field
            raise self.fail(where, f"expected a number, got {text!r}") from exc

    def optional_number(self, value: object, where: str, **kw: Any) -> float | None:
        return None if value is None else self.number(value, where, **kw)

    def integer(self, value: object, where: str, *, minimum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(where, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(where, f"must be >= {minimum}, got {value}")
        return int(value)

    def boolean(self, value: object, where: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {value!r}")
        return value

    def string(self, value: object, where: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(where, f"expected a non-empty string, got {value!r}")
        return value

    def choice(self, value: object, where: str, options: tuple[str, ...], *,
               upper: bool = False) -> str:
        if isinstance(value, str):
            v = value.upper() if upper else value.lower()
            if v in options:
                return v
        raise self.fail(where, f"must be one of {', '.join(options)}, got {value!r}")

    def vector(self, value: object, where: str, size: int | None = 3) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)):
            raise self.fail(where, f"expected a list of {size or 'some'} numbers, got {value!r}")
        if size is not None and len(value) != size:
            raise self.fail(where, f"expected {size} numbers, got {len(value)}")
        return tuple(self.number(x, f"{where}[{i}]") for i, x in enumerate(value))

    # -- sections ------------------------------------------------------------------------------

    def rotation(self, value: object, where: str) -> RotationSpec:
        m = self.mapping(value, where, ("euler", "euler_deg", "sequence", "matrix"))
        keys = [k for k in ("euler", "euler_deg", "matrix") if k in m]
        if len(keys) != 1:
            raise self.fail(where, "give exactly one of euler [rad], euler_deg [deg], matrix")
        seq = self.choice(m.get("sequence", "ZYZ"), f"{where}.sequence", _EULER_SEQUENCES, upper=True)
        if "matrix" in m:
            rows = m["matrix"]
            if not isinstance(rows, (list, tuple)) or len(rows) != 3:
                raise self.fail(f"{where}.matrix", "expected 3 rows of 3 numbers")
            mat = tuple(self.vector(r, f"{where}.matrix[{i}]") for i, r in enumerate(rows))
            self._check_rotation(mat, f"{where}.matrix")
            return RotationSpec(matrix=mat, sequence=seq)
        if "euler" in m:
            e = self.vector(m["euler"], f"{where}.euler")
        else:
            e = tuple(math.radians(x) for x in self.vector(m["euler_deg"], f"{where}.euler_deg"))
        return RotationSpec(euler=(e[0], e[1], e[2]), sequence=seq)

    def _check_rotation(self, mat: tuple[tuple[float, ...], ...], where: str) -> None:
        import numpy as np

        R = np.array(mat)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
            raise self.fail(where, "not a rotation matrix (orthonormal, det +1)")

    def segment(self, value: object, where: str, index: int) -> SegmentSpec:
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a mapping with a type, got {value!r}")
        kind = self.choice(value.get("type"), f"{where}.type", ("line", "hold", "circle"))
        name = self.string(value.get("name", f"{kind}_{index}"), f"{where}.name")
        if kind == "hold":
            m = self.mapping(value, where, ("type", "name", "duration"), ("duration",))
            return HoldSpec(name=name, duration=self.number(m["duration"], f"{where}.duration", positive=True))
        if kind == "line":
            m = self.mapping(value, where, ("type", "name", "to", "rotation", "law", "blend",
                                            "duration", "v_max", "a_max", "omega_max",
                                            "alpha_max", "orientation"), ("to",))
            to_raw = m["to"]
            to: Literal["next", "start"] | tuple[float, float, float]
            if isinstance(to_raw, str):
                to = self.choice(to_raw, f"{where}.to", ("next", "start"))  # type: ignore[assignment]
            else:
                p = self.vector(to_raw, f"{where}.to")
                to = (p[0], p[1], p[2])
            rotation = None if m.get("rotation") is None else self.rotation(m["rotation"], f"{where}.rotation")
            if isinstance(to, str) and rotation is not None:
                raise self.fail(f"{where}.rotation", f"not used with to: {to} (the target pose is given)")
            law, blend = self.law(m, where)
            timing = {k: self.optional_number(m.get(k), f"{where}.{k}", positive=True)
                      for k in ("duration", "v_max", "a_max", "omega_max", "alpha_max")}
            if timing["duration"] is None and (timing["v_max"] is None or timing["a_max"] is None):
                raise self.fail(where, "give duration, or v_max and a_max")
            if timing["duration"] is not None and any(timing[k] is not None for k in
                                                      ("v_max", "a_max", "omega_max", "alpha_max")):
                raise self.fail(where, "give duration or limits (v_max, a_max, ...), not both")
            orientation = self.choice(m.get("orientation", "slerp"), f"{where}.orientation",
                                      ("slerp", "euler"))
            return LineSpec(name=name, to=to, rotation=rotation, law=law, blend=blend,
                            orientation=orientation, **timing)  # type: ignore[arg-type]
        m = self.mapping(value, where, ("type", "name", "center", "radius", "normal",
                                        "start_angle", "direction", "arc", "law", "blend",
                                        "duration", "peak_speed", "rotation"),
                         ("center", "radius"))
        law, blend = self.law(m, where)
        duration = self.optional_number(m.get("duration"), f"{where}.duration", positive=True)
        peak = self.optional_number(m.get("peak_speed"), f"{where}.peak_speed", positive=True)
        if (duration is None) == (peak is None):
            raise self.fail(where, "give exactly one of duration [s] and peak_speed [m/s]")
        normal = self.vector(m.get("normal", [0.0, 0.0, 1.0]), f"{where}.normal")
        if math.hypot(*normal) < 1e-9:
            raise self.fail(f"{where}.normal", "a zero vector gives no plane")
        c = self.vector(m["center"], f"{where}.center")
        return CircleSpec(
            name=name, center=(c[0], c[1], c[2]),
            radius=self.number(m["radius"], f"{where}.radius", positive=True),
            normal=(normal[0], normal[1], normal[2]),
            start_angle=self.number(m.get("start_angle", 0.0), f"{where}.start_angle"),
            direction=self.choice(m.get("direction", "ccw"), f"{where}.direction", ("ccw", "cw")),  # type: ignore[arg-type]
            arc=self.number(m.get("arc", 2.0 * math.pi), f"{where}.arc", positive=True),
            law=law, blend=blend, duration=duration, peak_speed=peak,
            rotation=None if m.get("rotation") is None else self.rotation(m["rotation"], f"{where}.rotation"),
        )

    def law(self, m: dict[str, Any], where: str) -> tuple[str, float | None]:
        law = self.choice(m.get("law", "quintic"), f"{where}.law", _LAWS)
        blend = self.optional_number(m.get("blend"), f"{where}.blend", positive=True, maximum=0.5)
        if blend is not None and law != "trapezoidal":
            raise self.fail(f"{where}.blend", "only used with law: trapezoidal")
        return law, blend

    def gains(self, value: object, where: str) -> tuple[float, float]:
        if isinstance(value, dict):
            m = self.mapping(value, where, ("position", "orientation"), ("position", "orientation"))
            return (self.number(m["position"], f"{where}.position", nonnegative=True),
                    self.number(m["orientation"], f"{where}.orientation", nonnegative=True))
        g = self.number(value, where, nonnegative=True)
        return g, g

    def controller(self, value: object) -> ControllerSpec:
        m = self.mapping(value, "controller", ("type", "kp", "kd", "inverse", "dls_epsilon",
                                               "dls_lambda_max", "orientation_error",
                                               "euler_sequence", "saturate", "options"))
        options = m.get("options", {}) or {}
        if not isinstance(options, dict):
            raise self.fail("controller.options", "expected a mapping of the controller's options")
        kp = self.gains(m.get("kp", 1000.0), "controller.kp")
        kd = self.gains(m.get("kd", 50.0), "controller.kd")
        return ControllerSpec(
            type=self.choice(m.get("type", _CONTROLLERS[0]), "controller.type", _CONTROLLERS),
            kp_position=kp[0], kp_orientation=kp[1], kd_position=kd[0], kd_orientation=kd[1],
            inverse=self.choice(m.get("inverse", "inverse"), "controller.inverse", _INVERSES),
            dls_epsilon=self.number(m.get("dls_epsilon", 0.01), "controller.dls_epsilon", positive=True),
            dls_lambda_max=self.number(m.get("dls_lambda_max", 0.02), "controller.dls_lambda_max",
                                       nonnegative=True),
            orientation_error=self.choice(m.get("orientation_error", "euler"),
                                          "controller.orientation_error", _ORIENTATION_ERRORS),
            euler_sequence=self.choice(m.get("euler_sequence", "ZYZ"), "controller.euler_sequence",
                                       _EULER_SEQUENCES, upper=True),
            saturate=self.boolean(m.get("saturate", True), "controller.saturate"),
            options=dict(options),
        )

    def scenario(self, raw: dict[str, Any], default_name: str) -> Scenario:
        top = ("name", "description", "robot", "backend", "seed", "initial", "trajectory",
               "controller", "rates", "latency", "sensors", "payload", "plant", "duration",
               "metrics", "stability", "joint_limits", "placement", "external_wrench",
               "ft_sensor")
        m = self.mapping(raw, "", top, ("initial", "trajectory"))
        name = self.string(m.get("name", default_name), "name")
        description = m.get("description", "")
        if not isinstance(description, str):
            raise self.fail("description", "expected a string")
        robot = self.string(m.get("robot", "itech"), "robot")
        backend = self.choice(m.get("backend", "builtin"), "backend", _BACKENDS)
        seed = self.integer(m.get("seed", 0), "seed", minimum=0)

        initial = self.mapping(m["initial"], "initial", ("q",), ("q",))
        q0 = self.vector(initial["q"], "initial.q", size=None)
        if not q0:
            raise self.fail("initial.q", "expected one number per joint")

        traj = self.mapping(m["trajectory"], "trajectory", ("segments",), ("segments",))
        segs_raw = traj["segments"]
        if not isinstance(segs_raw, list) or not segs_raw:
            raise self.fail("trajectory.segments", "expected a non-empty list of segments")
        segments = tuple(self.segment(s, f"trajectory.segments[{i}]", i) for i, s in enumerate(segs_raw))
        names = [s.name for s in segments]
        if len(set(names)) != len(names):
            raise self.fail("trajectory.segments", f"segment names must be unique, got {names}")
        for i, s in enumerate(segments):
            if isinstance(s, LineSpec) and s.to == "next":
                if next_circle(segments, i) is None:
                    raise self.fail(f"trajectory.segments[{i}].to",
                                    "'next' needs a circle segment after the line "
                                    "(with only holds between them)")
        if isinstance(segments[0], CircleSpec):
            raise self.fail("trajectory.segments[0]",
                            "the first segment must be a line or a hold (the robot starts at FK(q0))")

        controller = self.controller(m.get("controller", {}))

        rates = self.mapping(m.get("rates", {}), "rates", ("physics_hz", "control_hz", "integrator"))
        physics_hz = self.number(rates.get("physics_hz", 1000.0), "rates.physics_hz", positive=True)
        control_hz = self.number(rates.get("control_hz", 250.0), "rates.control_hz", positive=True)
        if control_hz > physics_hz:
            raise self.fail("rates.control_hz", f"must not exceed rates.physics_hz ({physics_hz:g}), "
                                                f"got {control_hz:g}")
        ratio = physics_hz / control_hz
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise self.fail("rates.control_hz",
                            f"{control_hz:g} Hz does not divide the physics rate {physics_hz:g} Hz "
                            f"(the controller ticks every whole number of physics steps)")
        integrator = self.choice(rates.get("integrator", "rk4"), "rates.integrator", _INTEGRATORS)

        lat = self.mapping(m.get("latency", {}), "latency", ("delay_s", "jitter_s"))
        delay = self.number(lat.get("delay_s", 0.0), "latency.delay_s", nonnegative=True)
        jitter = self.number(lat.get("jitter_s", 0.0), "latency.jitter_s", nonnegative=True)

        sens = self.mapping(m.get("sensors", {}), "sensors",
                            ("encoder_counts_per_motor_turn", "position_noise_std",
                             "velocity_noise_std", "velocity_from"))
        counts = sens.get("encoder_counts_per_motor_turn")
        sensors = SensorSpec(
            encoder_counts_per_motor_turn=None if counts is None else
            self.integer(counts, "sensors.encoder_counts_per_motor_turn", minimum=1),
            position_noise_std=self.number(sens.get("position_noise_std", 0.0),
                                           "sensors.position_noise_std", nonnegative=True),
            velocity_noise_std=self.number(sens.get("velocity_noise_std", 0.0),
                                           "sensors.velocity_noise_std", nonnegative=True),
            velocity_from=self.choice("true" if sens.get("velocity_from", "true") is True
                                      else sens.get("velocity_from"), "sensors.velocity_from",
                                      _VELOCITY_FROM),
        )

        pay = self.mapping(m.get("payload", {}), "payload", ("mass_kg", "com_m", "attached_during"))
        during = pay.get("attached_during")
        attached: tuple[str, ...] | None = None
        if during is not None:
            if isinstance(during, str):
                during = [during]
            if not isinstance(during, list) or not during:
                raise self.fail("payload.attached_during", "expected a list of segment names or null")
            for i, n in enumerate(during):
                if n not in names:
                    raise self.fail(f"payload.attached_during[{i}]",
                                    f"no segment named {n!r}; segments are {', '.join(names)}")
            attached = tuple(str(n) for n in during)
        payload = PayloadSpec(
            mass_kg=self.number(pay.get("mass_kg", 0.0), "payload.mass_kg", nonnegative=True),
            com_m=self.vector(pay.get("com_m", [0.0, 0.0, 0.0]), "payload.com_m"),  # type: ignore[arg-type]
            attached_during=attached,
        )

        pl = self.mapping(m.get("plant", {}), "plant", ("friction", "viscous", "coulomb",
                                                        "mass_scale", "armature"))
        plant = PlantOptions(
            friction=self.choice(pl.get("friction", "none"), "plant.friction", _FRICTION),
            viscous=None if pl.get("viscous") is None else self.vector(pl["viscous"], "plant.viscous", len(q0)),
            coulomb=None if pl.get("coulomb") is None else self.vector(pl["coulomb"], "plant.coulomb", len(q0)),
            mass_scale=self.number(pl.get("mass_scale", 1.0), "plant.mass_scale", positive=True),
            armature=self.boolean(pl.get("armature", True), "plant.armature"),
        )

        dur = self.mapping(m.get("duration", {}), "duration", ("total_s", "settle_s"))
        total = self.optional_number(dur.get("total_s"), "duration.total_s", positive=True)
        settle = self.number(dur.get("settle_s", 0.5), "duration.settle_s", nonnegative=True)

        met = self.mapping(m.get("metrics", {}), "metrics", ("euler_sequence",))
        metrics_seq = self.choice(met.get("euler_sequence", "ZYZ"), "metrics.euler_sequence",
                                  _EULER_SEQUENCES, upper=True)

        st = self.mapping(m.get("stability", {}), "stability",
                          ("max_position_error_m", "max_joint_velocity_factor", "max_torque_factor"))
        stability = StabilitySpec(
            max_position_error_m=self.number(st.get("max_position_error_m", 0.5),
                                             "stability.max_position_error_m", positive=True),
            max_joint_velocity_factor=self.number(st.get("max_joint_velocity_factor", 5.0),
                                                  "stability.max_joint_velocity_factor", positive=True),
            max_torque_factor=self.number(st.get("max_torque_factor", 20.0),
                                          "stability.max_torque_factor", positive=True),
        )
        joint_limits = self.boolean(m.get("joint_limits", True), "joint_limits")
        if "placement" in m and not isinstance(m["placement"], dict):
            raise self.fail("placement", "expected a mapping (a record of the placement search)")

        from armdyn.sim.ft_sensor import FTSensorSettings
        from armdyn.sim.wrench import ExternalWrench
        try:
            wrench = ExternalWrench.from_dict(m.get("external_wrench"))
            ft = FTSensorSettings.from_dict(m.get("ft_sensor"))
        except ScenarioError as exc:
            raise ScenarioError(f"{self.source}: {exc}") from exc

        return Scenario(
            external_wrench=wrench, ft_sensor=ft,
            name=name, robot=robot, q0=q0, segments=segments, controller=controller,
            physics_hz=physics_hz, control_hz=control_hz, integrator=integrator,
            delay_s=delay, jitter_s=jitter, sensors=sensors, payload=payload, plant=plant,
            backend=backend, seed=seed, total_s=total, settle_s=settle,
            metrics_euler_sequence=metrics_seq, stability=stability, joint_limits=joint_limits,
            description=description, source=self.source,
        )
