# PD control with gravity compensation (thesis §4.2.1) on a joint-space path: every joint
# moves from q0 to a second configuration along one quintic (thesis eq. 4.1-4.2), rests, and
# comes back. A joint-space scenario: `type: joint` segments make a joint reference, and a
# joint-space controller (joint_pd_gravity, computed_torque) follows it. Units: SI (rad, s, Hz);
# gains KP in N·m/rad, KD in N·m·s/rad for this controller (tau = KP e + KD e' + g(q)).
name: joint-pd
description: >-
  PD + gravity compensation on a joint-space quintic path (ITECH): q0 -> q1 in 2 s, rest,
  back to q0 in 2 s; 250 Hz, per-joint gains near critical damping, physics at 1 kHz.
robot: itech
backend: builtin
seed: 0

initial:
  q: [1.290996, 0.297048, 1.068624, -1.939599, -0.148728, 0.155323]   # rad, at rest (pick-place's start)

trajectory:
  segments:
    - {type: hold, name: start, duration: 0.3}
    # offsets from q0 [rad] (frame: start): shoulder and elbow swing, wrist turns
    - {type: joint, name: swing, to: [0.4, -0.25, 0.3, 0.35, 0.3, -0.4], frame: start, law: quintic, duration: 2.0}
    - {type: hold, name: rest, duration: 0.5}
    - {type: joint, name: back, to: start, law: quintic, duration: 2.0}
    - {type: hold, name: settle, duration: 0.5}

controller:
  type: joint_pd_gravity          # tau = KP (q_d - q) + KD (qd_d - qd) + g(q)
  # one number for every joint, or one per joint. Chosen per joint from the inertia B_ii(q0)
  # (0.24, 0.18, 0.10, 0.11, 0.0023, 0.0042 kg·m²) for a bandwidth of 20-40 rad/s near
  # critical damping; the wrist's small inertia needs small gains at a 4 ms controller period
  # (KD dt / B_ii well below 2), or the loop is unstable (KP=400, KD=40 diverges in 0.04 s).
  kp: [100.0, 100.0, 60.0, 60.0, 4.0, 4.0]
  kd: [10.0, 10.0, 6.0, 6.0, 0.2, 0.2]
  saturate: true

rates: {physics_hz: 1000.0, control_hz: 250.0, integrator: rk4}
duration: {settle_s: 0.2}
