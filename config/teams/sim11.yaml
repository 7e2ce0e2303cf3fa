# Figure 7's simulation (section 5): 11 robots. Nine of the Patroller Agent type, one Identifier
# Agent and one robot that is both a Defuser Agent and a Laptop Agent. Schema: config/README.md.
team: sim11
organization: ied
description: the 11-robot simulation of Figure 7
agents:
  - {id: patroller-1, types: [Patroller]}
  - {id: patroller-2, types: [Patroller]}
  - {id: patroller-3, types: [Patroller]}
  - {id: patroller-4, types: [Patroller]}
  - {id: patroller-5, types: [Patroller]}
  - {id: patroller-6, types: [Patroller]}
  - {id: patroller-7, types: [Patroller]}
  - {id: patroller-8, types: [Patroller]}
  - {id: patroller-9, types: [Patroller]}
  # In Figure 7(a) Identifier 1 and Defuser 1 each patrol an area ("all 11 ... robots are assigned"
  # to PatrolArea goals), but Table 3 gives neither type Suspicious Object Detection, which the
  # Patroller role requires. The simulated robots evidently carried it, so it is added here;
  # without it those two could not be assigned PatrolArea and Figure 7 could not be reproduced.
  - id: identifier-1
    types: [Identifier]
    possesses: {SuspiciousObjectDetection: 1.0}
  - id: defuser-1                              # also the Laptop: UserInteraction and AreaDivider in Figure 7
    types: [Defuser, Laptop]
    possesses: {SuspiciousObjectDetection: 1.0}
