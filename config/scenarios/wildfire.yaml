# The second organization at work: precedence, a negative trigger and an OR decomposition.
# cadre-plan --org config/organizations/wildfire.yaml --team config/teams/wildfire.yaml --scenario config/scenarios/wildfire.yaml
scenario: wildfire-watch
description: "Three sectors are surveyed; one is withdrawn (negative trigger); smoke is confirmed by the first of two checks (OR); retardant waits for the perimeter (precedence)."
steps:
  - {event: sector, goal: PlanSurvey, params: {sector: north, area: [[0,0],[100,0],[100,50],[0,50]]}, label: planner opens the north sector}
  - {event: sector, goal: PlanSurvey, params: {sector: east, area: [[100,0],[200,0],[200,50],[100,50]]}, label: planner opens the east sector}
  - {event: sector, goal: PlanSurvey, params: {sector: south, area: [[0,50],[200,50],[200,100],[0,100]]}, label: planner opens the south sector}
  - {event: withdraw, goal: PlanSurvey, params: {sector: south}, label: "south is withdrawn: its survey goal is removed"}
  - {event: smoke, goal: {class: SurveySector, params: {sector: north}}, params: {sector: north, position: [40, 20]}, label: a scout sees smoke in the north}
  - {event: fire_confirmed, goal: ThermalCheck, params: {sector: north, position: [40, 20]}, label: "the thermal check confirms: the visual check is obviated"}
  - {achieved: ThermalCheck, label: confirmation done}
  - {achieved: MarkPerimeter, label: "perimeter marked: retardant may now be dropped"}
  - {agent_lost: tanker-1, label: a tanker drone is lost}
