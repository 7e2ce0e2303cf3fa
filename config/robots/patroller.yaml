# A P3-AT with a camera: the ied.yaml Patroller agent type. Schema: config/robots/README.md.
robot: patroller-1
organization: ied
agent_types: [Patroller]
description: Pioneer P3-AT with a forward camera, patrols search areas
devices:
  base: {tcp: "127.0.0.1:8101"}          # the simulator's (or MobileSim's) ARCOS port
  camera: {source: /dev/video0, mount: [0.20, 0.0, 0.0]}
health: {stall_factor: 0.3, battery_low_v: 11.5, battery_empty_v: 10.5, camera_min_score: 0.2}
roles:
  Patroller:
    rate_hz: 10
    max_speed: 0.4
    max_turn_rate: 1.0
    lookahead: 0.8
    sweep_width: 2.0                     # twice the distance at which the detector is reliable sideways
    dedupe_radius: 1.5
    min_confidence: 0.5
    max_range: 8.0
navigation:                              # the known map and how it drives (config/robots/README.md)
  map: ../worlds/ied-lab.yaml            # area + obstacles on the map (cadre-bridge --map overrides)
  robot_radius: 0.30
  margin: 0.15
state_file: patroller-1.outbox.json
