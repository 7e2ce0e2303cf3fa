# The paper's Figure 7: the 11-robot simulation. Eleven patrol areas (numbered 5 to 15 as in
# the figure); Patroller 3 fails (Figure 7b), then Patrollers 2, 4 and 6 (Figure 7c).
# cadre-plan --org config/organizations/ied.yaml --team config/teams/sim11.yaml --scenario config/scenarios/figure7.yaml
scenario: figure7
description: "Paper Figure 7, reassignments in the simulated 11-robot team."
steps:
  - {event: monitor, goal: {class: InteractWithUser}, params: {area: [[0,0],[110,0],[110,40],[0,40]]}, label: operator monitors the area}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '5', area: [[0,0],[10,0],[10,40],[0,40]]}, label: area 5}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '6', area: [[10,0],[20,0],[20,40],[10,40]]}, label: area 6}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '7', area: [[20,0],[30,0],[30,40],[20,40]]}, label: area 7}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '8', area: [[30,0],[40,0],[40,40],[30,40]]}, label: area 8}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '9', area: [[40,0],[50,0],[50,40],[40,40]]}, label: area 9}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '10', area: [[50,0],[60,0],[60,40],[50,40]]}, label: area 10}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '11', area: [[60,0],[70,0],[70,40],[60,40]]}, label: area 11}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '12', area: [[70,0],[80,0],[80,40],[70,40]]}, label: area 12}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '13', area: [[80,0],[90,0],[90,40],[80,40]]}, label: area 13}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '14', area: [[90,0],[100,0],[100,40],[90,40]]}, label: area 14}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: '15', area: [[100,0],[110,0],[110,40],[100,40]]}, label: area 15}
  - {agent_lost: patroller-3, label: Figure 7b - Patroller 3 fails}
  - {agent_lost: patroller-2, label: Figure 7c - Patroller 2 fails}
  - {agent_lost: patroller-4, label: Figure 7c - Patroller 4 fails}
  - {agent_lost: patroller-6, label: Figure 7c - Patroller 6 fails}
