# Universal Robots UR5 (CB-series).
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
  - name: shoulder_pan_joint
    type: revolute
    a: 0
    alpha: pi/2
    d: 0.089159
    theta: 0.0
    limits: {position: [-6.28318530718, 6.28318530718], velocity: 3.15, effort: 150}
    link:
      mass: 3.7
      com: [-2.60490984244e-50, 0, 0]
      inertia: [0.010267495893, 0.00666, 0.010267495893, -1.33347216568e-52, 0, -2.20895414915e-19]
  - name: shoulder_lift_joint
    type: revolute
    a: -0.425
    alpha: 0.0
    d: 0
    theta: 0.0
    limits: {position: [-6.28318530718, 6.28318530718], velocity: 3.15, effort: 150}
    link:
      mass: 8.393
      com: [0.145, 1.37103100305e-12, 0.13585]
      inertia: [0.0151074, 0.22689067591, 0.22689067591, 1.03701562959e-12, 2.59359710957e-17, -1.26997644527e-28]
  - name: elbow_joint
    type: revolute
    a: -0.39225
    alpha: 0.0
    d: 0
    theta: 0.0
    limits: {position: [-3.14159265359, 3.14159265359], velocity: 3.15, effort: 150}
    link:
      mass: 2.275
      com: [0.14225, 3.30519088576e-12, 0.01615]
      inertia: [0.004095, 0.049443313556, 0.049443313556, 2.22052046985e-13, 5.55356670432e-18, -2.71933167493e-29]
  - name: wrist_1_joint
    type: revolute
    a: 0
    alpha: pi/2
    d: 0.10915
    theta: 0.0
    limits: {position: [-6.28318530718, 6.28318530718], velocity: 3.2, effort: 28}
    link:
      mass: 1.219
      com: [0, -0.093, -4.00174338111e-12]
      inertia: [0.111172755531, 0.111172755531, 0.21942, 1.29823078132e-28, -1.06008450282e-12, -1.32564641454e-17]
  - name: wrist_2_joint
    type: revolute
    a: 0
    alpha: -pi/2
    d: 0.09465
    theta: 0.0
    limits: {position: [-6.28318530718, 6.28318530718], velocity: 3.2, effort: 28}
    link:
      mass: 1.219
      com: [0, 0.094650000004, 9.71445146547e-17]
      inertia: [0.111172755531, 0.21942, 0.111172755531, 1.06008450282e-12, 6.49123094367e-29, 6.62823207264e-18]
  - name: wrist_3_joint
    type: revolute
    a: 0
    alpha: 0.0
    d: 0.0823
    theta: 0.0
    limits: {position: [-6.28318530718, 6.28318530718], velocity: 3.2, effort: 28}
    link:
      mass: 0.1879
      com: [-9.2692520326e-13, 4.00172950332e-12, -0.0823]
      inertia: [0.0171364731454, 0.033822, 0.0171364731454, 1.63404329844e-13, 1.00056812257e-29, 1.02169385271e-18]
