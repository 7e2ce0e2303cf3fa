# The paper's lab run (section 5) as a cadre-sim world: a 20 x 20 m monitored area, two IEDs, two
# inert look-alikes, one obstacle, a safe zone in a corner. Robots follow config/teams/lab.yaml
# and the agent types of config/organizations/ied.yaml: three patrollers (Patroller: Movement,
# SuspiciousObjectDetection -> base + camera), an identifier (Identifier: ExplosiveDeviceDetection
# -> base + trace detector) and a defuser (Defuser: ExplosiveDeviceDetection and
# ExplosiveDeviceDisposal -> base + trace detector + gripper). Schema: config/worlds/README.md.
world: ied-lab
description: the section 5 lab run
area: [[0, 0], [20, 0], [20, 20], [0, 20]]
safe_zone: [[17, 0.5], [19.5, 0.5], [19.5, 3], [17, 3]]
trace_reach_m: 1.0
camera: {width: 640, height: 480, hfov_deg: 60, rate_hz: 5, height_m: 0.4}
objects:
  - {id: ied-1, kind: ied, position: [6.0, 14.0], size: [0.30, 0.20]}
  - {id: ied-2, kind: ied, position: [14.5, 7.5], size: [0.30, 0.20]}
  - {id: inert-1, kind: inert, position: [4.0, 6.0], size: [0.30, 0.20]}
  - {id: inert-2, kind: inert, position: [15.0, 16.0], size: [0.30, 0.20]}
obstacles:
  - {id: crate, polygon: [[9, 9], [11, 9], [11, 11], [9, 11]]}
robots:
  - {id: patroller-1, start: [1.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-2, start: [2.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-3, start: [3.0, 1.0, 90], devices: [base, camera]}
  - {id: identifier-1, start: [4.0, 1.0, 90], devices: [base, trace_detector]}
  - {id: defuser-1, start: [5.0, 1.0, 90], devices: [base, trace_detector, gripper]}
