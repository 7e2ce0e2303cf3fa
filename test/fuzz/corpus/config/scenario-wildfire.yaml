scenario: smoke-in-sector-2
steps:
  - {event: sector, goal: PlanSurvey, params: {sector: s1, area: [[0, 0], [100, 0], [100, 100], [0, 100]]}}
  - {event: sector, goal: PlanSurvey, params: {sector: s2, area: [[100, 0], [200, 0], [200, 100]]}}
  - {event: smoke, goal: {class: SurveySector, params: {sector: s2}}, params: {sector: s2, position: [150, 40]}}
  - {event: fire_confirmed, goal: ThermalCheck, params: {sector: s2, position: [150, 40]}}
  - {event: withdraw, goal: PlanSurvey, params: {sector: s1}}
  - {achieved: MarkPerimeter}
  - {agent_lost: tanker-1}
  - {possesses: {agent: thermal-1, capability: Flight, value: 0.3}}
