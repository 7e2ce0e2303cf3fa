# A second domain for cadre: a drone-and-rover team that watches a forest for wildfires.
# It exercises what the IED organization does not: an OR decomposition (either check confirms a
# smoke report), a negative trigger (a withdrawn sector removes its survey goal), precedence (the
# perimeter is marked before retardant is dropped), non-default rcf kinds, a per-agent goal limit,
# a role restriction and a pin. Schema: config/README.md.
organization: wildfire
description: >
  A ground station plans survey sectors; scout and thermal drones survey them for smoke and check
  smoke reports; a confirmed fire gets a perimeter marked by a rover and then a retardant drop.

capabilities:
  - {id: Communication, description: radio link to the team}
  - {id: MissionPlanning, description: splits the forest into survey sectors and can withdraw them}
  - {id: Flight, description: can fly and hold position; quality falls with battery and wind}
  - {id: SmokeDetection, description: spots smoke plumes in camera images}
  - {id: ThermalImaging, description: a radiometric thermal camera}
  - {id: Camera, description: a daylight camera for close visual inspection}
  - {id: GroundMovement, description: drives off-road}
  - {id: RetardantPayload, description: carries and releases fire retardant}

events:
  - id: sector
    params: {sector: string, area: polygon}
    description: the planner publishes a sector to survey
  - id: withdraw
    params: {sector: string}
    description: the planner withdraws a sector (airspace closed, or already burnt)
  - id: smoke
    params: {sector: string, position: point}
    description: a surveyor saw smoke
  - id: fire_confirmed
    params: {sector: string, position: point}
    description: a thermal or visual check found fire

goals:
  root: WatchForest
  classes:
    - id: WatchForest
      decomposition: and
      children: [PlanSurvey, SurveySector, ConfirmFire, RespondToFire]
    - id: PlanSurvey                            # created by the initial trigger
    - id: SurveySector
      params: {sector: string, area: polygon}
    - id: ConfirmFire                           # settled by either check; the other is obviated
      params: {sector: string, position: point}
      decomposition: or
      children: [ThermalCheck, VisualCheck]
    - id: ThermalCheck
      params: {sector: string, position: point}
    - id: VisualCheck
      params: {sector: string, position: point}
    - id: RespondToFire
      params: {sector: string, position: point}
      decomposition: and
      children: [MarkPerimeter, DropRetardant]
    - id: MarkPerimeter
      params: {position: point}
    - id: DropRetardant
      params: {position: point}
  triggers:
    - {from: PlanSurvey, to: SurveySector, on: sector}
    - {from: PlanSurvey, to: SurveySector, on: withdraw, negative: true}
    - {from: SurveySector, to: ConfirmFire, on: smoke}
    - {from: ThermalCheck, to: RespondToFire, on: fire_confirmed}
    - {from: VisualCheck, to: RespondToFire, on: fire_confirmed}
  precedes:
    - {before: MarkPerimeter, after: DropRetardant}   # within one RespondToFire

console:                                        # the operator console's names (config/README.md)
  agent_type: GroundStation                     # run the console as the ground station: --id ground-station
  monitor:                                      # `monitor AREA`: the operator names a sector to survey
    goal: PlanSurvey
    event: sector
    area_param: area
    params: {sector: operator}                  # the event's other parameter
  objects:                                      # a smoke report is named by its sector
    goals: [ConfirmFire, ThermalCheck, VisualCheck, RespondToFire]
    positive: [RespondToFire]                   # a confirmed fire
    id_param: sector
    position_param: position
  areas:
    subareas: [SurveySector]
    area_param: area
    name_param: sector
  # no identify: no role asks the operator; no divide: the Planner role publishes the sectors

roles:
  - id: Planner
    requires: [Communication, MissionPlanning]
    achieves: {PlanSurvey: 1.0}
  - id: Surveyor
    requires: [Communication, Flight, SmokeDetection]
    achieves: {SurveySector: 1.0}
    rcf: minimum                                # a survey is as good as its weakest part
  - id: ThermalInspector
    requires: [Communication, Flight, ThermalImaging]
    achieves: {ThermalCheck: 1.0}
    rcf: geometric_mean
  - id: VisualInspector
    requires: [Communication, Flight, Camera]
    achieves: {VisualCheck: 0.6}                # a daylight camera confirms less reliably
  - id: PerimeterMarker
    requires: [Communication, GroundMovement]
    achieves: {MarkPerimeter: 1.0}
  - id: RetardantDropper
    requires: [Communication, Flight, RetardantPayload]
    achieves: {DropRetardant: 1.0}
    rcf: weighted_mean
    weights: {RetardantPayload: 3.0, Flight: 2.0}   # Communication keeps the default weight 1

agent_types:
  - id: GroundStation
    possesses: {Communication: 1.0, MissionPlanning: 1.0}
  - id: ScoutDrone
    possesses: {Communication: 1.0, Flight: 1.0, SmokeDetection: 0.8, Camera: 1.0}
  - id: ThermalDrone
    possesses: {Communication: 1.0, Flight: 0.9, ThermalImaging: 1.0, SmokeDetection: 0.9, Camera: 0.6}
  - id: TankerDrone
    possesses: {Communication: 1.0, Flight: 0.7, RetardantPayload: 1.0}
  - id: Rover
    possesses: {Communication: 0.8, GroundMovement: 1.0}

policies:
  assignment:
    max_goals_per_agent: 2                      # a drone flies at most two sectors or checks at once
    one_role_per_agent: false
    role_restrictions:
      - {role: Planner, only: true, types: [GroundStation]}
    pins:
      - {goal: PlanSurvey, agent: ground-station}
  reorganization:
    least_workload: false
    stability: true
    on_change: full                             # few goals: reconsider everything on a change
    degrade_threshold: 0.5                      # replan when a drone's potential halves (battery, wind)
  behavioural:
    - {on: unassignable, action: escalate}
    - {on: agent_lost, action: escalate}
    - {on: fire_confirmed, action: escalate}    # a person is told about every confirmed fire
    - {on: reorganized, action: log}
