"""Random, physically valid serial chains and shared helpers for the core cross-checks.

``random_dh_model(rng, n, convention, prismatic, gravity)`` builds an n-joint DH chain with
random geometry (some α snapped to 0 / ±π/2, some a or d zero, as real arms have), random
link masses, centres of mass and inertias that satisfy the triangle inequality (a box rotated
at random), an optional random tool transform, and random gravity direction.

``CHAINS`` is the fixed list of chains every cross-check runs on: n in {2, 3, 6, 7, 12}, both
DH conventions, all-revolute and a revolute/prismatic mix, plus the ITECH arm.

Tests import this file after putting ``tests/`` on ``sys.path`` (see the test modules).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

import armdyn
from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.model.model import Model
from armdyn.robot import Robot

RTOL = 1e-9
N_STATES = 5


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    qv = rng.normal(size=4)
    w, x, y, z = qv / np.linalg.norm(qv)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def random_inertia(rng: np.random.Generator, mass: float) -> np.ndarray:
    """(3, 3) inertia about the CoM of a solid box of ``mass`` with random sides, rotated."""
    a, b, c = rng.uniform(0.02, 0.3, size=3)
    D = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    R = _random_rotation(rng)
    I = R @ D @ R.T
    return 0.5 * (I + I.T)


def random_dh_model(rng: np.random.Generator, n: int, convention: str = "standard_dh",
                    prismatic: float = 0.0, gravity: bool = True, tool: bool = True,
                    armature: bool = False) -> Model:
    """A random n-joint chain; a fraction ``prismatic`` of its joints (at least one if
    ``prismatic`` > 0, at random places) is prismatic, the rest revolute."""
    choices = np.array([0.0, math.pi / 2, -math.pi / 2, math.pi])
    k = max(1, round(prismatic * n)) if prismatic > 0 else 0
    slides = set(rng.choice(n, size=min(k, n), replace=False).tolist()) if k else set()
    joints = []
    for i in range(n):
        is_prism = i in slides
        alpha = (float(rng.choice(choices)) if rng.random() < 0.5
                 else float(rng.uniform(-math.pi, math.pi)))
        a = 0.0 if rng.random() < 0.3 else float(rng.uniform(-0.4, 0.4))
        d = 0.0 if rng.random() < 0.3 else float(rng.uniform(-0.4, 0.4))
        mass = float(rng.uniform(0.2, 3.0))
        joints.append(DHJoint(
            a=a, alpha=alpha, d=d, theta=float(rng.uniform(-math.pi, math.pi)),
            type="prismatic" if is_prism else "revolute", name=f"j{i + 1}",
            mass=mass, com=rng.uniform(-0.2, 0.2, size=3), inertia=random_inertia(rng, mass),
            lower=-0.5 if is_prism else -math.pi, upper=0.5 if is_prism else math.pi,
            rotor_inertia=float(rng.uniform(0.0, 0.05)) if armature else 0.0,
        ))
    T = None
    if tool:
        T = np.eye(4)
        T[:3, :3] = _random_rotation(rng)
        T[:3, 3] = rng.uniform(-0.2, 0.2, size=3)
    g = rng.normal(size=3)
    g = 9.81 * g / np.linalg.norm(g) if gravity else np.zeros(3)
    return model_from_dh(joints, convention=convention, name=f"random{n}_{convention}",
                         gravity=g, tool=T)


@dataclass(frozen=True)
class Chain:
    """One test chain: an id for pytest, its seed and parameters."""

    id: str
    n: int
    convention: str
    prismatic: float
    seed: int


CHAINS: tuple[Chain, ...] = tuple(
    Chain(f"{'std' if conv == 'standard_dh' else 'mdh'}{n}{'p' if pr else 'r'}", n, conv, pr,
          1000 * n + 10 * k + (pr > 0))
    for k, conv in enumerate(("standard_dh", "modified_dh"))
    for n in (2, 3, 6, 7, 12)
    for pr in (0.0, 0.35)
)
CHAIN_IDS: tuple[str, ...] = ("itech",) + tuple(c.id for c in CHAINS)


@functools.lru_cache(maxsize=None)
def robot_for(chain_id: str) -> Robot:
    """The Robot of a chain id (``"itech"`` or an id of :data:`CHAINS`), cached."""
    if chain_id == "itech":
        return armdyn.load_robot("itech")
    c = next(c for c in CHAINS if c.id == chain_id)
    return Robot(random_dh_model(np.random.default_rng(c.seed), c.n, c.convention, c.prismatic))


@functools.lru_cache(maxsize=None)
def pin_for(chain_id: str):  # -> (pin.Model, pin.Data, frame id)
    """Pinocchio model, data and end-frame id of a chain (cached)."""
    from peers import to_pinocchio

    pm, fid = to_pinocchio(robot_for(chain_id).model)
    return pm, pm.createData(), fid


def random_q(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """Joint positions within the limits (revolute ±π where unbounded, prismatic ±0.5 m)."""
    m = robot.model
    lo = np.where(np.isfinite(m.lower), m.lower, np.where(m.is_revolute, -math.pi, -0.5))
    hi = np.where(np.isfinite(m.upper), m.upper, np.where(m.is_revolute, math.pi, 0.5))
    return rng.uniform(lo, hi)


def states(chain_id: str, count: int = N_STATES, seed: int = 7):
    """``count`` random (q, q̇, q̈, τ) tuples for a chain, reproducible."""
    robot = robot_for(chain_id)
    rng = np.random.default_rng(seed + sum(map(ord, chain_id)))
    out = []
    for _ in range(count):
        n = robot.dof
        out.append((random_q(robot, rng), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n),
                    rng.uniform(-10, 10, n)))
    return out


def assert_close(actual: np.ndarray, expected: np.ndarray, what: str, rtol: float = RTOL) -> None:
    """|actual − expected| <= rtol · max(1, max |expected|), elementwise."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    scale = max(1.0, float(np.max(np.abs(expected))) if expected.size else 1.0)
    err = float(np.max(np.abs(actual - expected))) if expected.size else 0.0
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:.0e} x {scale:.3g}"
