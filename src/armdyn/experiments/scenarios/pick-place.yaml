# The thesis's §5.4 task (Figures 5.22-5.30, Table 5.7): from a start pose to an object, pick it
# up, carry it to a target, put it down, go back to the start pose -- at lower speed and
# acceleration than the circle; task-space inverse dynamics at 250 Hz, KP=1000, KD=50.
# Units: SI (m, rad, s, kg, Hz). x0 points down (gravity +9.81 along x0), so "above" is -x0.
name: pick-place
description: >-
  Thesis §5.4: start -> above object -> object -> (grasp, 0.5 kg attached) lift -> carry ->
  lower onto the target -> (release) -> retreat -> back to the start pose; straight lines at
  <= 0.2 m/s and <= 0.5 m/s^2, orientation constant; 250 Hz, KP=1000, KD=50.
robot: itech
backend: builtin
seed: 0

# Start pose: FK(q0) = [0.389320, 0.042387, 0.321799] m, in front of the arm and 0.39 m below
# the shoulder, with the orientation held for the whole task (ZYZ far from its singularity).
# q0 comes from the same placement search as the circle (python -m armdyn.experiments.placement):
# sigma_min(J) = 0.092 at the start, and along the whole task path (warm-started IK through
# every waypoint) sigma_min(J) >= 0.0976 and every joint >= 0.897 rad from its limits.
initial:
  q: [1.290996, 0.297048, 1.068624, -1.939599, -0.148728, 0.155323]   # rad, at rest

# Object at start + [0.05, 0.10, 0.00] m, target at start + [0.05, -0.10, 0.05] m; the gripper
# approaches and leaves both from 6 cm above (-x0). Lines use the minimum-time quintic law under
# v_max / a_max (thesis eq. 4.5 for the quintic), orientation unchanged.
trajectory:
  # The positions below are in the base frame of this arm at this start configuration
  # (its start pose FK(q)): on another arm (robot: edited, or --robot) the motion is
  # moved to that arm's start pose, and its start configuration is searched for.
  written_for: {robot: itech, q: [1.290996, 0.297048, 1.068624, -1.939599, -0.148728, 0.155323]}
  segments:
    - {type: hold, name: start, duration: 0.3}
    - {type: line, name: approach, to: [0.379320, 0.142387, 0.321799], v_max: 0.2, a_max: 0.5, law: quintic}
    - {type: line, name: descend,  to: [0.439320, 0.142387, 0.321799], v_max: 0.1, a_max: 0.3, law: quintic}
    - {type: hold, name: grasp, duration: 0.5}
    - {type: line, name: lift,     to: [0.379320, 0.142387, 0.321799], v_max: 0.1, a_max: 0.3, law: quintic}
    - {type: line, name: carry,    to: [0.379320, -0.057613, 0.371799], v_max: 0.2, a_max: 0.5, law: quintic}
    - {type: line, name: lower,    to: [0.439320, -0.057613, 0.371799], v_max: 0.1, a_max: 0.3, law: quintic}
    - {type: hold, name: release, duration: 0.5}
    - {type: line, name: retreat,  to: [0.379320, -0.057613, 0.371799], v_max: 0.1, a_max: 0.3, law: quintic}
    - {type: line, name: return,   to: start, v_max: 0.2, a_max: 0.5, law: quintic}
    - {type: hold, name: rest, duration: 1.0}

controller:
  type: task_space_id                 # task-space inverse dynamics, thesis §4.2.2-4.2.4
  kp: 1000.0
  kd: 50.0
  inverse: auto                       # J^-1 (thesis eq. 4.15) on 6 joints; on more, J+ with
                                      # the start pose as null-space posture (docs/scenarios.md)
  orientation_error: euler
  euler_sequence: ZYZ
  saturate: true

rates: {physics_hz: 1000.0, control_hz: 250.0, integrator: rk4}
latency: {delay_s: 0.0, jitter_s: 0.0}
sensors: {encoder_counts_per_motor_turn: null, position_noise_std: 0.0, velocity_noise_std: 0.0, velocity_from: "true"}
# The object: 0.5 kg (the thesis does not give its mass; 0.5 kg is a light object for a
# 2-finger gripper), a point mass at the end frame, unknown to the controller, carried from the
# end of the grasp (start of "lift") until the start of "release".
payload: {mass_kg: 0.5, com_m: [0.0, 0.0, 0.0], attached_during: [lift, carry, lower]}
plant: {friction: none, mass_scale: 1.0, armature: true}
duration: {settle_s: 0.2}
metrics: {euler_sequence: ZYZ}
stability: {max_position_error_m: 0.5, max_joint_velocity_factor: 5.0, max_torque_factor: 20.0}
