# Figure 7's eleven-robot simulation (section 5) as a cadre-sim world, robots as in
# config/teams/sim11.yaml: nine patrollers (base + camera), identifier-1 (base + trace detector,
# and a camera: the team file gives it SuspiciousObjectDetection so it can patrol) and defuser-1
# (base + trace detector + gripper, and a camera for the same reason). A 30 x 30 m area, three
# IEDs, three inert look-alikes, two obstacles, a safe zone. Schema: config/worlds/README.md.
world: sim11
description: the Figure 7 simulation, 11 robots
area: [[0, 0], [30, 0], [30, 30], [0, 30]]
safe_zone: [[26, 0.5], [29.5, 0.5], [29.5, 4], [26, 4]]
trace_reach_m: 1.0
camera: {width: 640, height: 480, hfov_deg: 60, rate_hz: 5, height_m: 0.4}
objects:
  - {id: ied-1, kind: ied, position: [7.0, 22.0]}
  - {id: ied-2, kind: ied, position: [21.0, 12.5]}
  - {id: ied-3, kind: ied, position: [25.0, 26.0]}
  - {id: inert-1, kind: inert, position: [5.0, 9.0]}
  - {id: inert-2, kind: inert, position: [15.0, 24.0]}
  - {id: inert-3, kind: inert, position: [27.0, 18.0]}
obstacles:
  - {id: container, polygon: [[12, 12], [16, 12], [16, 15], [12, 15]]}
  - {id: wall, polygon: [[20, 20], [21, 20], [21, 26], [20, 26]]}
robots:
  - {id: patroller-1, start: [2.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-2, start: [4.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-3, start: [6.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-4, start: [8.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-5, start: [10.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-6, start: [12.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-7, start: [14.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-8, start: [16.0, 1.0, 90], devices: [base, camera]}
  - {id: patroller-9, start: [18.0, 1.0, 90], devices: [base, camera]}
  - {id: identifier-1, start: [20.0, 1.0, 90], devices: [base, trace_detector, camera]}
  - {id: defuser-1, start: [22.0, 1.0, 90], devices: [base, trace_detector, gripper, camera]}
