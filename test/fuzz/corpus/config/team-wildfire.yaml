# A wildfire-watch team for config/organizations/wildfire.yaml. Schema: config/README.md.
team: wildfire
organization: wildfire
description: one ground station, three scout drones, a thermal drone, two tankers and a rover
agents:
  - {id: ground-station, types: [GroundStation]}
  - {id: scout-1, types: [ScoutDrone]}
  - {id: scout-2, types: [ScoutDrone]}
  - id: scout-3
    types: [ScoutDrone]
    possesses: {SmokeDetection: 0.5}            # older camera: spots smoke less reliably
  - {id: thermal-1, types: [ThermalDrone]}
  - {id: tanker-1, types: [TankerDrone]}
  - {id: tanker-2, types: [TankerDrone]}
  - {id: rover-1, types: [Rover]}
