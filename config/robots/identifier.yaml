# A P3-AT with a camera and an explosive-trace detector on CAN: the ied.yaml Identifier agent type.
robot: identifier-1
organization: ied
agent_types: [Identifier]
description: Pioneer P3-AT with a camera and a trace detector, identifies suspicious objects
devices:
  base: {serial: /dev/ttyS0, baud: 9600}
  can: {interface: can0, trace_detector: 16}
  camera: {source: /dev/video0, mount: [0.20, 0.0, 0.0]}
roles:
  MachineIdentifier:
    rate_hz: 5
    max_speed: 0.3
    standoff: 0.45                       # where the trace sample is taken (m from the object: as close as it stands)
    samples: 3
    defuse_ppb: 400                      # mean at or above, confidently: an IED
    inert_ppb: 50                        # mean at or below, confidently: inert
    min_confidence: 0.6
    sample_timeout_s: 10
navigation:                              # the known map and how it drives (config/robots/README.md)
  map: ../worlds/ied-lab.yaml            # area + obstacles on the map (cadre-bridge --map overrides)
  robot_radius: 0.30
  margin: 0.15
state_file: identifier-1.outbox.json
