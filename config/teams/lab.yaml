# The paper's laboratory team (section 5, Figure 6): three Pioneer 3-AT robots of the Patroller
# Agent type and one laptop of the Laptop Agent type. Schema: config/README.md.
team: lab
organization: ied
description: three P3-AT patrollers and the operator's laptop, patrolling search areas A to E
agents:
  - {id: patroller-1, types: [Patroller]}
  - {id: patroller-2, types: [Patroller]}
  - {id: patroller-3, types: [Patroller]}
  - {id: laptop, types: [Laptop]}
