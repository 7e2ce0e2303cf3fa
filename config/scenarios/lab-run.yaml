# The paper's section 5 lab run: three P3-AT patrollers and a laptop monitor a crossing
# split into areas A to E; robot 1 is disabled, then robot 2.
# cadre-plan --org config/organizations/ied.yaml --team config/teams/lab.yaml --scenario config/scenarios/lab-run.yaml
scenario: lab-run
description: "Paper section 5, the lab experiment (Figure 6): five areas, then patroller-1 and patroller-2 disabled."
steps:
  - {event: monitor, goal: {class: InteractWithUser}, params: {area: [[0,0],[50,0],[50,30],[0,30]]}, label: operator monitors the crossing}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: A, area: [[0,0],[10,0],[10,30],[0,30]]}, label: area divider announces area A}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: B, area: [[10,0],[20,0],[20,30],[10,30]]}, label: area divider announces area B}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: C, area: [[20,0],[30,0],[30,30],[20,30]]}, label: area divider announces area C}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: D, area: [[30,0],[40,0],[40,30],[30,30]]}, label: area divider announces area D}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: E, area: [[40,0],[50,0],[50,30],[40,30]]}, label: area divider announces area E}
  - {achieved: {class: DivideArea}, label: the division is done; the patrols go on}
  - {agent_lost: patroller-1, label: robot 1 is turned off}
  - {agent_lost: patroller-2, label: robot 2 is turned off}
