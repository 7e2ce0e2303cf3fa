# A small world for the disposal system test (test/system/team_sim_test.cpp): one IED a few metres
# ahead of the patroller, the safe zone close by, so the whole chain of goals takes about a minute.
world: dispose-test
description: one IED, one patroller, one identifier, one defuser
area: [[0, 0], [8, 0], [8, 8], [0, 8]]
safe_zone: [[6, 0.5], [7.5, 0.5], [7.5, 2], [6, 2]]
trace_reach_m: 1.0
camera: {width: 640, height: 480, hfov_deg: 60, rate_hz: 5, height_m: 0.4}
objects:
  - {id: ied-1, kind: ied, position: [2.0, 4.5], size: [0.30, 0.20]}
robots:
  - {id: patroller-1, start: [1.0, 1.0, 90], devices: [base, camera]}
  - {id: identifier-1, start: [3.0, 1.0, 90], devices: [base, trace_detector]}
  - {id: defuser-1, start: [4.0, 1.0, 90], devices: [base, trace_detector, gripper]}
