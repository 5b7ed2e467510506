# The thesis's circle (§5.2, the file circle.yaml) with an unknown payload estimated while the arm
# moves and fed into the controller's model: the step its conclusion (§6) names. Everything but
# the controller is circle.yaml's (same placement, trajectory, rates, plant); --payload M sets
# the plant's payload (a point mass at the end frame, the reading circle.yaml uses), which the
# controller does not know at the start.
# Estimator: recursive least squares (no forgetting) of the payload's 10 inertial parameters
# from the joint torques through the dynamics regressor, one equation set per controller
# period (the torque sent, the measured states at both ends, q̈ from their velocity
# difference); with the orientation held constant the payload's inertia is not excited and
# is reported not identifiable. source: wrench uses the wrist F/T sensor instead (the ft_sensor
# block below, noise-free by default).
name: circle-adaptive
description: >-
  Thesis §5.2's circle with an unknown payload (--payload M) estimated online from the joint
  torques and fed into the task-space inverse dynamics model (adaptive), 250 Hz, KP=1000, KD=50.
robot: itech
backend: builtin
seed: 0

# Where the circle is, and why (python -m armdyn.experiments.placement repeats the search, ~40 s).
# The ITECH arm has no spherical wrist (a6 = 0.217 m), so with a fixed orientation many 10 cm
# circles pass near singular configurations. The search sampled 4000 centre configurations
# q_c (seed 1), kept those whose orientation is far from the ZYZ Euler singularity
# (|sin theta| >= 0.5: the controller's and the metric's Euler angles stay regular), followed
# the centre -> start line and the circle with warm-started IK in the three base planes, and
# kept paths whose joints stay >= 0.35 rad from their limits and whose reference torques stay
# < 80 % of the limits; it ranks them by the smallest singular value of J along the path.
# Last, it simulated the thesis's payload case on the best 60 (2 kg unknown to the controller,
# 250 Hz, KP=1000, KD=50) and kept only placements where that run stays stable, as the thesis
# reports it does (Table 5.4): in the 5 best-ranked placements (sigma_min 0.0955-0.0992) the
# payload's sag drives the arm into a singular configuration and the run diverges.
# Chosen: the best that passes, 6th by sigma_min (95 % of the best score):
#   circle centre [m]: [-0.021951, 0.014290, 0.240909] = FK(q0) (the run starts at the centre)
#   plane normal x0 = [1, 0, 0]: the circle lies in the y0-z0 plane, horizontal (x0 points
#     down), at shoulder height, 0.24 m out along z0
#   orientation (ZYZ, deg): [-30.9958, 105.3510, 64.4560], held constant
#   score: sigma_min(J) along the path = 0.0940, joint-limit margin 0.512 rad (29.4 deg),
#     peak |qd|/qd_max = 1.04 (no 10 cm circle at 0.86 m/s found keeps every joint under its
#     rated speed: the best needs 1.03 times; armdyn's plant, like the thesis's Gazebo model,
#     does not limit joint speed), peak |tau|/tau_max = 0.20 on the reference; the 2 kg run's
#     max position error was 282.6 mm.
placement:
  center_m: [-0.021951, 0.014290, 0.240909]
  normal: x0
  euler_zyz_deg: [-30.9958, 105.3510, 64.4560]
  sigma_min: 0.0940
  joint_limit_margin_rad: 0.512
  peak_joint_speed_ratio: 1.04
  peak_torque_ratio: 0.20

initial:
  q: [-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085]   # rad, at rest

trajectory:
  # The positions below are in the base frame of this arm at this start configuration
  # (its start pose FK(q)): on another arm (robot: edited, or --robot) the motion is
  # moved to that arm's start pose, and its start configuration is searched for.
  written_for: {robot: itech, q: [-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085]}
  segments:
    # centre -> circle start (10 cm), orientation unchanged; quintic, peak 0.19 m/s.
    - {type: line, name: approach, to: next, duration: 1.0, law: quintic}
    - {type: hold, name: settle, duration: 0.2}
    # Timing: trapezoidal speed on the arc with blend 0.228 and peak speed 0.86 m/s: the
    # tangential acceleration is then 0.86^2 (1 - 0.228) / (0.628 * 0.228) = 3.99 m/s^2, the
    # thesis's figure, and the circle takes 0.946 s. A 10 cm circle at 0.86 m/s has a
    # centripetal acceleration of 0.86^2 / 0.1 = 7.40 m/s^2, so the total |a| peaks at
    # sqrt(3.99^2 + 7.40^2) = 8.40 m/s^2 at the end of the speed-up: the thesis's 3.99 m/s^2
    # cannot be the total acceleration of that circle, and matches its path (tangential)
    # acceleration. armdyn reports both (peak_acceleration_m_s2: total; and
    # peak_tangential_acceleration_m_s2).
    - type: circle
      name: circle
      center: [-0.021951, 0.014290, 0.240909]
      radius: 0.1
      normal: [1.0, 0.0, 0.0]
      start_angle: 0.0
      direction: ccw
      law: trapezoidal
      blend: 0.228
      peak_speed: 0.86
    # 4 s at rest after the circle: the settling is in the figures, and a loop that is unstable
    # (e.g. 50 Hz, KP=200, KD=50 with one period of delay: a slowly growing oscillation) has
    # the time to show it.
    - {type: hold, name: stop, duration: 4.0}

controller:
  type: adaptive_task_space_id        # thesis §4.2.2-4.2.4 with the payload estimated online
  kp: 1000.0                          # or {position: 900, orientation: 1200}
  kd: 50.0
  inverse: auto                       # J^-1 (thesis eq. 4.15) on 6 joints; on more, J+ with
                                      # the start pose as null-space posture (docs/scenarios.md)
  orientation_error: euler            # Euler-angle errors (thesis eq. 4.23)
  euler_sequence: ZYZ
  saturate: true                      # clip at the effort limits (Table 1.1)
  options:
    source: torque                    # torque (regressor) | wrench (wrist F/T sensor)
    parameters: full                  # m, m c, I about the end frame
    forgetting: 1.0                   # constant payload: no forgetting
    adapt: true

# the wrist force/torque sensor: sampled at the control rate (mean wrench over each period)
ft_sensor: {rate_hz: 250.0, force_noise_std: 0.0, torque_noise_std: 0.0}

rates:
  physics_hz: 1000.0
  control_hz: 250.0                   # torques held between ticks (zero-order hold)
  integrator: rk4

latency: {delay_s: 0.0, jitter_s: 0.0}
sensors: {encoder_counts_per_motor_turn: null, position_noise_std: 0.0, velocity_noise_std: 0.0, velocity_from: "true"}
payload: {mass_kg: 2.0, com_m: [0.0, 0.0, 0.0], attached_during: null}   # --payload M sets mass_kg
plant: {friction: none, mass_scale: 1.0, armature: true}
duration: {settle_s: 0.5}             # run = trajectory + settle_s
metrics: {euler_sequence: ZYZ}
stability: {max_position_error_m: 0.5, max_joint_velocity_factor: 5.0, max_torque_factor: 20.0}
