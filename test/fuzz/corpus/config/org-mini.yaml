organization: mini
capabilities: [{id: Movement}, {id: Communication}]
events: [{id: patrol, params: {area_id: string, area: polygon, n: int, ok: bool, w: real, at: point}}]
goals:
  root: Root
  classes:
    - {id: Root, decomposition: or, children: [Plan, Patrol]}
    - {id: Plan}
    - {id: Patrol, params: {area_id: string, area: polygon}}
  triggers: [{from: Plan, to: Patrol, on: patrol}, {from: Plan, to: Patrol, on: patrol, negative: true}]
  precedes: [{before: Plan, after: Patrol}]
roles:
  - {id: Planner, requires: [Communication], achieves: {Plan: 1.0}, rcf: weighted_mean, weights: {Communication: 2}}
  - {id: Patroller, requires: [Communication, Movement], achieves: {Patrol: 0.5}, rcf: geometric_mean}
agent_types:
  - {id: Robot, possesses: {Communication: 1.0, Movement: 1.0}}
policies:
  assignment:
    max_goals_per_agent: 3
    one_role_per_agent: true
    role_restrictions: [{role: Planner, only: false, agents: [r1], types: [Robot]}]
    pins: [{goal: Patrol, match: {area_id: A}, agent: r1}]
  reorganization: {least_workload: false, stability: false, on_change: full, degrade_threshold: 0.25}
  behavioural: [{on: patrol, action: log}, {on: reorganized, action: escalate}]
