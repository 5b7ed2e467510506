# ITECH 6-joint humanoid arm (Istanbul Technical University).
# Every number below is from O. Cebe, "Inverse Dynamics Control of a Humanoid Robot Arm",
# M.Sc. thesis, ITU 2017 (the thesis), unless a comment says otherwise. SI units throughout.
#
# Kinematics: thesis Table 2.1 (standard DH, eq. 2.6) and Appendix A (link lengths).
# Masses, centres of mass and inertias: thesis Appendix B. CoM is printed in mm in the link
#   (DH) frames; inertias in g·mm² (1 g·mm² = 1e-9 kg·m²), about the CoM with the link frame's
#   axes. (About the link origin, link 6 would need I_yy >= m·(x²+z²) ≈ 1.3e7 g·mm²; the table
#   gives 2.4e6, so the printed values are about the CoM.)
# Typos resolved:
#   - I_1 is printed with I_yz = 4861 above the diagonal and -48461 below it: we use 4861,
#     symmetric (the printed upper triangle; the lower value looks like a slip of the keyboard).
#   - The sixth inertia matrix is printed as "I_5" a second time: it is I_6.
# Gravity: the thesis sets the base acceleration to [-g, 0, 0] (eq. 2.49) in Siciliano's
#   convention (p̈_0 − g_0), so gravity is +9.81 m/s² along x_0: x_0 points down and at q = 0
#   the arm hangs straight down along x_0, as a humanoid arm does.
# Limits: torque and position range from Table 1.1. Velocity limits are the motors' maximum
#   speeds (Table 1.2: EC90 5000 rpm, EC60 6000 rpm) through the 1:140 harmonic drives
#   (thesis §5.3.1): 5000·2π/60/140 = 3.740 rad/s, 6000·2π/60/140 = 4.488 rad/s.
# Motors: gear ratio 140 (harmonic drives, §5.3.1). The thesis gives no rotor inertia or
#   friction (its Gazebo model had none), so armature and friction are zero here.
name: itech
convention: standard_dh
gravity: [9.81, 0.0, 0.0]
source: >
  O. Cebe, Inverse Dynamics Control of a Humanoid Robot Arm, M.Sc. thesis, Istanbul Technical
  University, 2017: Table 1.1, Table 1.2, Table 2.1, Appendix A and B.
joints:
  - name: joint1
    type: revolute
    a: 0.0
    alpha: -pi/2
    d: 0.16496                 # Appendix A "Base"
    theta: 0.0
    limits: {position: [-pi, pi], velocity: 3.740, effort: 71.3}
    link:
      mass: 1.7621
      com: [0.0, 0.01220, 0.00030]
      # [ixx, iyy, izz, ixy, ixz, iyz]; I_yz = 4861 (typo -48461 below the diagonal)
      inertia: [3525915e-9, 2019491e-9, 3776165e-9, 444e-9, 34e-9, 4861e-9]
    motor: {gear_ratio: 140.0, rotor_inertia: 0.0}
  - name: joint2
    type: revolute
    a: 0.0
    alpha: pi/2
    d: 0.0
    theta: pi/2                # Table 2.1: θ_2 + π/2
    limits: {position: [-2*pi/3, 2*pi/3], velocity: 3.740, effort: 71.3}
    link:
      mass: 1.3727
      com: [0.00037, -0.00226, 0.08480]
      inertia: [3924797e-9, 3371160e-9, 1643140e-9, 4315e-9, -1241e-9, 274684e-9]
    motor: {gear_ratio: 140.0, rotor_inertia: 0.0}
  - name: joint3
    type: revolute
    a: 0.0
    alpha: -pi/2
    d: 0.219                   # Appendix A "Arm"
    theta: 0.0
    limits: {position: [-2*pi/3, 2*pi/3], velocity: 4.488, effort: 34.8}
    link:
      mass: 1.2878
      com: [-0.00040, 0.00897, -0.00226]
      inertia: [1964360e-9, 1316183e-9, 1695363e-9, 4451e-9, 14951e-9, 8007e-9]
    motor: {gear_ratio: 140.0, rotor_inertia: 0.0}
  - name: joint4
    type: revolute
    a: 0.0
    alpha: pi/2
    d: 0.0
    theta: 0.0
    limits: {position: [-pi, pi], velocity: 4.488, effort: 34.8}
    link:
      mass: 1.2701
      com: [0.00035, 0.00340, 0.08338]
      inertia: [3305476e-9, 2824665e-9, 1478336e-9, -9407e-9, -3142e-9, -361337e-9]
    motor: {gear_ratio: 140.0, rotor_inertia: 0.0}
  - name: joint5
    type: revolute
    a: 0.0
    alpha: -pi/2
    d: 0.213                   # Appendix A "Forearm"
    theta: 0.0
    limits: {position: [-2*pi/3, 2*pi/3], velocity: 4.488, effort: 34.8}
    link:
      mass: 1.2878
      com: [0.00040, 0.00897, 0.00226]
      inertia: [1964360e-9, 1316183e-9, 1695363e-9, -4451e-9, 14951e-9, -8007e-9]
    motor: {gear_ratio: 140.0, rotor_inertia: 0.0}
  - name: joint6
    type: revolute
    a: 0.21718                 # Appendix A "Hand" (Robotiq 2-finger gripper)
    alpha: 0.0
    d: 0.0
    theta: -pi/2               # Table 2.1: θ_6 − π/2
    limits: {position: [-pi, pi], velocity: 4.488, effort: 34.8}
    link:
      mass: 0.5465
      com: [-0.15406, 0.0, -0.00736]
      # printed as a second "I_5" in Appendix B: it is I_6
      inertia: [810649e-9, 2392078e-9, 2015807e-9, 68e-9, 274614e-9, 22e-9]
    motor: {gear_ratio: 140.0, rotor_inertia: 0.0}
