# Every step kind once, for the IED organization and the lab team.
scenario: every-kind
description: one step of each kind
steps:
  - {event: monitor, goal: {class: InteractWithUser}, params: {area: [[0, 0], [50, 0], [50, 30], [0, 30]]}, label: operator monitors the crossing}
  - {event: patrol, goal: {class: DivideArea}, params: {area_id: A, area: [[0, 0], [10, 0], [10, 30]]}}
  - {event: identify, goal: {class: PatrolArea, params: {area_id: A}}, params: {object: obj-1, position: [4.5, 12]}}
  - {event: uncertain, goal: MachineIdentification, params: {object: obj-1, position: [4.5, 12]}}
  - {achieved: {class: PatrolArea, params: {area_id: A}}}
  - {failed: {id: 7}}
  - {agent_lost: patroller-1}
  - {agent_added: {id: patroller-4, types: [Patroller], possesses: {Movement: 0.8}}}
  - {possesses: {agent: patroller-2, capability: Movement, value: 0.0}}
  - {command: decommission, agent: patroller-3}
  - {command: readmit, agent: patroller-3}
  - {command: pin, goal: {class: PatrolArea, params: {area_id: A}}, agent: patroller-4}
  - {command: unpin, goal: {class: PatrolArea, params: {area_id: A}}}
  - {command: forbid, role: Patroller, agent: laptop}
  - {command: allow, role: Patroller, agent: laptop}
