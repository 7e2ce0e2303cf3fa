# A P3-AT with a trace detector and a gripper on CAN: the ied.yaml Defuser agent type. In the paper's
# 11-robot simulation Defuser 1 is also the Laptop (it divides the area): it has AreaDivisionAlgorithm.
robot: defuser-1
organization: ied
agent_types: [Defuser, Laptop]
description: Pioneer P3-AT with a gripper and a trace detector, carries IEDs to the safe zone
devices:
  base: {tcp: "127.0.0.1:8102"}
  can: {interface: can0, trace_detector: 16, gripper: 17, heartbeat_grace_s: 2}   # a 2 s lapse keeps the capability
software: {AreaDivisionAlgorithm: 1.0}
roles:
  Defuser:
    rate_hz: 5
    max_speed: 0.25                      # slow while carrying
    grip_distance: 0.35
    backoff_distance: 0.5
    gripper_timeout_s: 8
    grip_attempts: 2                     # closes per approach
    approaches: 3                        # back off and re-approach after missed closes, then fail
  MachineIdentifier: {rate_hz: 5, max_speed: 0.3}
  AreaDivider: {rate_hz: 1, areas: 0, team_wait_s: 3}
safe_zone: {center: [18.25, 1.75], radius: 1.0}   # config/worlds/ied-lab.yaml's safe zone
navigation:                              # the known map and how it drives (config/robots/README.md)
  map: ../worlds/ied-lab.yaml            # area + obstacles on the map (cadre-bridge --map overrides)
  robot_radius: 0.30
  margin: 0.15
state_file: defuser-1.outbox.json
