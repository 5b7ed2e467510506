# Impedance control on the ITECH arm (beyond the thesis: its §6 asks for impedance control for
# human-robot interaction). The arm holds the circle scenario's start pose as a spring-damper in
# task space; a hand pushes the end effector along y0 (horizontal: x0 points down), the force
# rising to 10 N over 1 s (so the run traces the force-deflection line slowly), held, then let go
# at once at 3 s; the arm yields by F / K = 10 N / 500 N/m = 20 mm, then returns.
# Damping: ratio 1 on every task-space mode (critically damped, D = 2 Λ^½ (Λ^-½ K Λ^-½)^½ Λ^½),
# so the return has no overshoot; a smaller damping_ratio overshoots as a second-order system
# with that ratio does (at most exp(-pi ζ / sqrt(1 - ζ²)) of the deflection).
# Units: SI (m, rad, s, N, N/m, N·m/rad).
name: push
description: >-
  Impedance control: hold a pose with K = 500 N/m (position) and 50 N·m/rad (orientation),
  critically damped; a push along y0 rising to 10 N from 0.5 s to 1.5 s, let go at 3 s; the arm
  yields 20 mm and returns.
robot: itech
backend: builtin
seed: 0

initial:
  q: [-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085]   # the circle's start, rad

trajectory:
  segments:
    - {type: hold, name: hold, duration: 5.0}

controller:
  type: impedance
  saturate: true
  options:
    stiffness_position: 500.0         # N/m
    stiffness_orientation: 50.0       # N·m/rad
    damping_ratio: 1.0                # per task-space mode

external_wrench:
  kind: push
  force_n: [0.0, 10.0, 0.0]           # base frame, at the end frame's origin
  torque_nm: [0.0, 0.0, 0.0]
  start_s: 0.5
  duration_s: 2.5                     # let go at 3.0 s
  ramp_s: 1.0                         # rises linearly to the full force over 1 s

rates:
  physics_hz: 1000.0
  control_hz: 250.0
  integrator: rk4

latency: {delay_s: 0.0, jitter_s: 0.0}
sensors: {encoder_counts_per_motor_turn: null, position_noise_std: 0.0, velocity_noise_std: 0.0, velocity_from: "true"}
payload: {mass_kg: 0.0}
plant: {friction: none, mass_scale: 1.0, armature: true}
duration: {settle_s: 0.0}
metrics: {euler_sequence: ZYZ}
stability: {max_position_error_m: 0.5, max_joint_velocity_factor: 5.0, max_torque_factor: 20.0}
