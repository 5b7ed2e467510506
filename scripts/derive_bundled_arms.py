"""Write the bundled UR5 and Panda robot files from their published DH tables and the
inertial data of the URDFs that example-robot-data ships (a test dependency).

    python scripts/derive_bundled_arms.py      # rewrites src/armdyn/model/robots/{ur5,panda}.yaml

Kinematics come from the makers' DH tables; masses, centres of mass and inertias from the
URDF, re-expressed in the DH link frames. The script checks that the DH model and the URDF
model place every link identically (up to the constant frame change it prints) before writing.
"""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

import numpy as np

from armdyn.model.dh import DHJoint, model_from_dh
from armdyn.model.transforms import rot_z4
from armdyn.model.urdf import load_urdf
from armdyn.robot import Robot

OUT = Path(__file__).resolve().parents[1] / "src" / "armdyn" / "model" / "robots"
PI = math.pi


def urdf_path(name: str) -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or []:
        if str(f).endswith(name):
            return Path(str(dist.locate_file(f)))
    raise FileNotFoundError(name)


def link_inertials_in_dh(urdf_model, dh_rows, convention, base) -> list[tuple]:
    """(mass, com, inertia) of each URDF link expressed in the DH frame of that link."""
    dh = Robot(model_from_dh([DHJoint(a=a, alpha=al, d=d, theta=th, mass=1.0,
                                      inertia=np.eye(3) * 1e-2) for a, al, d, th in dh_rows],
                             convention=convention))
    ru = Robot(urdf_model)
    rng = np.random.default_rng(0)
    X = None
    for q in [np.zeros(ru.dof), rng.uniform(-1, 1, ru.dof), rng.uniform(-1, 1, ru.dof)]:
        Ju = ru.joint_poses(q)
        Ld = dh.link_poses(q)[1:]
        Xq = [np.linalg.inv(base @ Ld[i]) @ Ju[i] for i in range(ru.dof)]
        if X is None:
            X = Xq
        assert all(np.allclose(X[i], Xq[i], atol=1e-9) for i in range(ru.dof)), \
            "the DH table and the URDF do not describe the same chain"
    out = []
    for i in range(ru.dof):
        R, p = X[i][:3, :3], X[i][:3, 3]
        out.append((float(urdf_model.mass[i]), R @ urdf_model.com[i] + p,
                    R @ urdf_model.inertia[i] @ R.T))
    return out


def fmt(x: float) -> str:
    return f"{x:.12g}"


def angle(x: float) -> str:
    for k, s in ((0.0, "0.0"), (PI / 2, "pi/2"), (-PI / 2, "-pi/2"), (PI, "pi")):
        if abs(x - k) < 1e-12:
            return s
    return fmt(x)


def joint_yaml(name, a, alpha, d, theta, lim, inertial) -> str:
    m, c, I = inertial
    lo, hi, vel, eff = lim
    return (f"  - name: {name}\n    type: revolute\n    a: {fmt(a)}\n    alpha: {angle(alpha)}\n"
            f"    d: {fmt(d)}\n    theta: {angle(theta)}\n"
            f"    limits: {{position: [{fmt(lo)}, {fmt(hi)}], velocity: {fmt(vel)}, effort: {fmt(eff)}}}\n"
            f"    link:\n      mass: {fmt(m)}\n      com: [{', '.join(fmt(v) for v in c)}]\n"
            f"      inertia: [{', '.join(fmt(v) for v in (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))}]\n")


def write_ur5() -> None:
    rows = [(0.0, PI / 2, 0.089159, 0.0), (-0.425, 0.0, 0.0, 0.0), (-0.39225, 0.0, 0.0, 0.0),
            (0.0, PI / 2, 0.10915, 0.0), (0.0, -PI / 2, 0.09465, 0.0), (0.0, 0.0, 0.0823, 0.0)]
    um = load_urdf(urdf_path("ur_description/urdf/ur5_robot.urdf"), base_link="base_link",
                   tip_link="tool0")
    inert = link_inertials_in_dh(um, rows, "standard_dh", rot_z4(PI))
    head = """# Universal Robots UR5 (CB-series).
# Kinematics: Universal Robots' published standard DH table for the UR5 (d1 = 0.089159,
#   a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823; alpha = pi/2, 0, 0,
#   pi/2, -pi/2, 0). Frame 0 is the controller's "base" frame; the ROS URDF's base_link is
#   this frame turned by pi about z.
# Masses, centres of mass and inertias (about the CoM): ur_description's ur5_robot.urdf as
#   shipped by example-robot-data 6.0.0, re-expressed in the DH link frames by
#   scripts/derive_bundled_arms.py (which checks that the two descriptions place every link
#   identically). Position, velocity and effort limits from the same URDF.
# No friction or rotor inertia is published: both are zero here.
name: ur5
convention: standard_dh
gravity: [0.0, 0.0, -9.81]
base_link: base        # the URDF's frame "base" (base_link turned by pi about z) is DH frame 0
tip_link: tool0        # DH frame 6 is the URDF's tool0
source: >
  Universal Robots DH parameters (UR5); inertial data and limits from ur_description
  (example-robot-data 6.0.0, ur5_robot.urdf).
joints:
"""
    body = "".join(joint_yaml(um.joint_names[i], *rows[i],
                              (um.lower[i], um.upper[i], um.velocity_limit[i], um.effort_limit[i]),
                              inert[i]) for i in range(6))
    (OUT / "ur5.yaml").write_text(head + body)


def write_panda() -> None:
    # Franka Emika's published modified (Craig) DH table: row i holds a_{i-1}, d_i, alpha_{i-1}
    rows = [(0.0, 0.0, 0.333, 0.0), (0.0, -PI / 2, 0.0, 0.0), (0.0, PI / 2, 0.316, 0.0),
            (0.0825, PI / 2, 0.0, 0.0), (-0.0825, -PI / 2, 0.384, 0.0), (0.0, PI / 2, 0.0, 0.0),
            (0.088, PI / 2, 0.0, 0.0)]
    # the hand is fixed to link 8 (fixed to link 7); the finger joints are off the chain to
    # link 7, so the import locks them at 0 and merges hand and fingers into link 7
    pm = load_urdf(urdf_path("panda_description/urdf/panda.urdf"), base_link="panda_link0",
                   tip_link="panda_link7")
    assert pm.metadata["locked"] == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    inert = link_inertials_in_dh(pm, rows, "modified_dh", np.eye(4))
    head = """# Franka Emika Panda (7 joints), modified (Craig) DH convention.
# Kinematics: Franka Emika's published DH table (a = 0, 0, 0, 0.0825, -0.0825, 0, 0.088;
#   d = 0.333, 0, 0.316, 0, 0.384, 0, 0; alpha = 0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2;
#   flange d = 0.107 as the tool).
# Masses, centres of mass and inertias (about the CoM) and limits: franka_description's
#   panda.urdf as shipped by example-robot-data 6.0.0 (its link frames are the DH frames),
#   checked and written by scripts/derive_bundled_arms.py. Link 7 carries the hand and both
#   fingers (the finger joints locked at 0, closed), merged as armdyn's URDF import merges
#   them: this is the arm as shipped, with its gripper. No rotor inertia or friction is
#   given there (its damping tags are not identified values), so both are zero here.
name: panda
convention: modified_dh
gravity: [0.0, 0.0, -9.81]
base_link: panda_link0
tip_link: panda_link8  # the flange: DH frame 7 and the tool d = 0.107
tool: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, 0.0]}
source: >
  Franka Emika Panda DH parameters (modified DH); inertial data and limits from
  franka_description (example-robot-data 6.0.0, panda.urdf).
joints:
"""
    body = "".join(joint_yaml(pm.joint_names[i], rows[i][0], rows[i][1], rows[i][2], rows[i][3],
                              (pm.lower[i], pm.upper[i], pm.velocity_limit[i], pm.effort_limit[i]),
                              inert[i]) for i in range(7))
    (OUT / "panda.yaml").write_text(head + body)


if __name__ == "__main__":
    write_ur5()
    write_panda()
    print("wrote", OUT / "ur5.yaml", OUT / "panda.yaml")
