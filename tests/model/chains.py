"""Random, physically valid DH chains for the model front-end and exporter tests.

``random_dh_model(rng, n, convention, prismatic, gravity)`` draws DH parameters (some α snapped
to 0 / ±π/2 and some a, d zeroed, as real arms have), link masses in [0.2, 3] kg, CoMs within
±0.15 m of the DH frame origin, inertias about the CoM from random positive second moments
(so the principal moments always satisfy the triangle inequality) rotated at random, position
limits on about half of the joints, friction, gear ratios and rotor inertias (armature), and a
random base and tool transform. With ``gravity=True`` gravity has norm 9.81 m/s² and a random
direction in the base frame; with ``gravity=False`` it is zero.

Import it after putting this folder on ``sys.path``.
"""

from __future__ import annotations

import numpy as np

from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.model.model import Model


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """(3, 3) uniformly random proper rotation (QR of a Gaussian matrix)."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def random_transform(rng: np.random.Generator, reach: float = 0.2) -> np.ndarray:
    """(4, 4) random rigid transform with translation in [-reach, reach]³ [m]."""
    T = np.eye(4)
    T[:3, :3] = random_rotation(rng)
    T[:3, 3] = rng.uniform(-reach, reach, 3)
    return T


def random_inertia(rng: np.random.Generator, mass: float) -> np.ndarray:
    """(3, 3) rotational inertia about the CoM [kg·m²] of a body of ``mass`` [kg]: principal
    moments (y+z, x+z, x+y)·m from second moments x, y, z > 0, rotated at random."""
    x, y, z = rng.uniform(1e-4, 2e-2, 3)
    D = mass * np.diag([y + z, x + z, x + y])
    R = random_rotation(rng)
    I = R @ D @ R.T
    return 0.5 * (I + I.T)


def _snap(rng: np.random.Generator, value: float, choices: tuple[float, ...]) -> float:
    return float(rng.choice(choices)) if rng.random() < 0.5 else value


def random_dh_model(rng: np.random.Generator, n: int, convention: str = "standard_dh",
                    prismatic: float = 0.0, gravity: bool = True) -> Model:
    """A random n-joint DH chain (see the module docstring).

    Args:
        rng: the random generator (the model is a pure function of its state).
        n: number of joints.
        convention: "standard_dh" or "modified_dh".
        prismatic: probability that a joint is prismatic.
        gravity: random gravity of 9.81 m/s² if True, zero if False.
    """
    joints = []
    for i in range(n):
        kind = "prismatic" if rng.random() < prismatic else "revolute"
        mass = float(rng.uniform(0.2, 3.0))
        bounded = rng.random() < 0.5
        if kind == "revolute":
            lower, upper = (-float(rng.uniform(0.5, 3.0)), float(rng.uniform(0.5, 3.0))) \
                if bounded else (-np.inf, np.inf)
        else:
            lower, upper = -float(rng.uniform(0.05, 0.5)), float(rng.uniform(0.05, 0.5))
        gear = float(rng.uniform(1.0, 150.0))
        joints.append(DHJoint(
            a=_snap(rng, float(rng.uniform(-0.4, 0.4)), (0.0,)),
            alpha=_snap(rng, float(rng.uniform(-np.pi, np.pi)), (0.0, np.pi / 2, -np.pi / 2)),
            d=_snap(rng, float(rng.uniform(-0.3, 0.3)), (0.0,)),
            theta=_snap(rng, float(rng.uniform(-np.pi, np.pi)), (0.0, np.pi / 2)),
            type=kind, name=f"j{i + 1}", mass=mass,
            com=rng.uniform(-0.15, 0.15, 3), inertia=random_inertia(rng, mass),
            lower=lower, upper=upper,
            velocity_limit=float(rng.uniform(0.5, 10.0)),
            effort_limit=float(rng.uniform(5.0, 200.0)),
            viscous=float(rng.uniform(0.0, 2.0)), coulomb=float(rng.uniform(0.0, 1.0)),
            gear_ratio=gear, rotor_inertia=float(rng.uniform(0.0, 2e-5)),
        ))
    if gravity:
        g = rng.normal(size=3)
        g = 9.81 * g / np.linalg.norm(g)
    else:
        g = np.zeros(3)
    return model_from_dh(joints, convention=convention, name=f"random{n}",  # type: ignore[arg-type]
                         gravity=g, base=random_transform(rng, 0.5),
                         tool=random_transform(rng, 0.1), source="tests/model/chains.py")
