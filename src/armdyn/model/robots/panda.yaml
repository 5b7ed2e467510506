# Franka Emika Panda (7 joints), modified (Craig) DH convention.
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
  - name: panda_joint1
    type: revolute
    a: 0
    alpha: 0.0
    d: 0.333
    theta: 0.0
    limits: {position: [-2.8973, 2.8973], velocity: 2.175, effort: 87}
    link:
      mass: 4.970684
      com: [0.003875, 0.002081, -0.04762]
      inertia: [0.70337, 0.70661, 0.009117, -0.000139, 0.006772, 0.019169]
  - name: panda_joint2
    type: revolute
    a: 0
    alpha: -pi/2
    d: 0
    theta: 0.0
    limits: {position: [-1.7628, 1.7628], velocity: 2.175, effort: 87}
    link:
      mass: 0.646926
      com: [-0.003141, -0.02872, 0.003495]
      inertia: [0.007962, 0.02811, 0.025995, -0.003925, 0.010254, 0.000704]
  - name: panda_joint3
    type: revolute
    a: 0
    alpha: pi/2
    d: 0.316
    theta: 0.0
    limits: {position: [-2.8973, 2.8973], velocity: 2.175, effort: 87}
    link:
      mass: 3.228604
      com: [0.027518, 0.039252, -0.066502]
      inertia: [0.037242, 0.036155, 0.01083, -0.004761, -0.011396, -0.012805]
  - name: panda_joint4
    type: revolute
    a: 0.0825
    alpha: pi/2
    d: 0
    theta: 0.0
    limits: {position: [-3.0718, -0.0698], velocity: 2.175, effort: 87}
    link:
      mass: 3.587895
      com: [-0.05317, 0.104419, 0.027454]
      inertia: [0.025853, 0.019552, 0.028323, 0.007796, -0.001332, 0.008641]
  - name: panda_joint5
    type: revolute
    a: -0.0825
    alpha: -pi/2
    d: 0.384
    theta: 0.0
    limits: {position: [-2.8973, 2.8973], velocity: 2.61, effort: 12}
    link:
      mass: 1.225946
      com: [-0.011953, 0.041065, -0.038437]
      inertia: [0.035549, 0.029474, 0.008627, -0.002117, -0.004037, 0.000229]
  - name: panda_joint6
    type: revolute
    a: 0
    alpha: pi/2
    d: 0
    theta: 0.0
    limits: {position: [-0.0175, 3.7525], velocity: 2.61, effort: 12}
    link:
      mass: 1.666555
      com: [0.060149, -0.014117, -0.010517]
      inertia: [0.001964, 0.004354, 0.005433, 0.000109, -0.001158, 0.000341]
  - name: panda_joint7
    type: revolute
    a: 0.088
    alpha: pi/2
    d: 0
    theta: 0.0
    limits: {position: [-2.8973, 2.8973], velocity: 2.61, effort: 12}
    link:
      mass: 1.495522
      com: [0.00172087429763, 0.00136035441716, 0.100485281149]
      inertia: [0.0165298537126, 0.0141072486422, 0.00667695555664, 0.000394892297119, -0.000706695710615, -0.00105110532705]
