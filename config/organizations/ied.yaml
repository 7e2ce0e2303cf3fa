# The IED-detection organization of the paper (DeLoach et al., "Runtime models for multi-robot
# reorganization"): the GMoDS goal model of Figure 3 (section 3.1), the roles of Table 1, the
# capabilities of Table 2 and the agent types of Table 3. Schema: config/README.md.
organization: ied
description: >
  A heterogeneous team monitors an area for improvised explosive devices: an operator names the
  area, the team divides it into search areas, robots patrol them, suspicious objects are
  identified by machine (or by the operator when the machine is uncertain) and IEDs are defused.

capabilities:                                   # Table 2
  - id: UserInterface
    description: displays monitored area, robot location, location and classification of suspicious objects to operator
  - id: AreaDivisionAlgorithm
    description: algorithm partitions the monitoring area into smaller search areas is provided by the capability
  - id: Communication
    description: used to communicate assignments, events, and application specific information
  - id: Movement
    description: enables robots to move and includes collision avoidance
  - id: SuspiciousObjectDetection
    description: algorithm detects objects with certain profile (e.g., IED); uses sensors such as sonars, cameras, explosive detectors
  - id: ExplosiveDeviceDetection
    description: similar to suspicious object detection but with more accurate classification ability
  - id: HumanIdentificationDisplay
    description: interacts directly with operator; presents information and returns responses to object identification requests
  - id: ExplosiveDeviceDisposal
    description: allows robots to dispose of IEDs; uses robot gripper to pick up and move an IED to a safe location

events:                                         # section 3.1; params are copied into the new goal
  - id: monitor
    params: {area: polygon}
    description: the operator names an area to monitor for IEDs (raised while interacting with the user)
  - id: patrol
    params: {area_id: string, area: polygon}
    description: the area divider has made a search area (raised while dividing the area)
  - id: identify
    params: {object: string, position: point}
    description: a patroller found a suspicious object
  - id: uncertain
    params: {object: string, position: point}
    description: machine identification could not classify the object; ask the operator
  - id: defuse
    params: {object: string, position: point}
    description: the object is an IED (by machine or by the operator)

goals:                                          # Figure 3
  root: MonitorIEDs
  classes:
    - id: MonitorIEDs
      decomposition: and
      children: [InteractWithUser, MonitorArea, IdentifyObject, DefuseIED]
    - id: InteractWithUser                      # the only goal the initial trigger creates
    - id: MonitorArea
      params: {area: polygon}
      decomposition: and
      children: [DivideArea, PatrolArea]
    - id: DivideArea                            # not triggered: created with its MonitorArea, inherits area
      params: {area: polygon}
    - id: PatrolArea
      params: {area_id: string, area: polygon}
    - id: IdentifyObject
      params: {object: string, position: point}
      decomposition: and
      children: [MachineIdentification, HumanIdentification]
    - id: MachineIdentification                 # not triggered: created with its IdentifyObject
      params: {object: string, position: point}
    - id: HumanIdentification
      params: {object: string, position: point}
    - id: DefuseIED
      params: {object: string, position: point}
  triggers:
    - {from: InteractWithUser, to: MonitorArea, on: monitor}
    - {from: DivideArea, to: PatrolArea, on: patrol}
    - {from: PatrolArea, to: IdentifyObject, on: identify}
    - {from: MachineIdentification, to: HumanIdentification, on: uncertain}
    - {from: MachineIdentification, to: DefuseIED, on: defuse}
    - {from: HumanIdentification, to: DefuseIED, on: defuse}
  precedes: []                                  # the IED tree has no precedence

objects:                                        # one object per physical thing (config/README.md)
  report: identify                              # a patroller's report of a suspicious object
  id_param: object                              # replaced by the team's id: object-1, object-2, ...
  position_param: position
  gate_m: 3.0                                   # a report within 3 m of a known object is that object

console:                                        # the operator console's names (config/README.md)
  agent_type: Laptop                            # the console's agent: UserInteraction, AreaDivider, HumanIdentifier
  monitor:                                      # `monitor AREA`
    goal: InteractWithUser                      # raised while pursuing it
    event: monitor
    area_param: area
  objects:                                      # goals whose parameters name an object (id and position: objects:)
    goals: [IdentifyObject, MachineIdentification, HumanIdentification, DefuseIED]
    positive: [DefuseIED]                       # a DefuseIED goal for an object: it is an IED
  identify:                                     # `identify OBJECT ied|inert`
    goal: HumanIdentification                   # an Active one awaits the operator's answer
    answer: defuse                              # ied: raise defuse on it; inert: it is achieved
  areas:                                        # the map
    monitored: [MonitorArea]
    subareas: [PatrolArea]
    area_param: area
    name_param: area_id
  divide:                                       # the console's agent as AreaDivider
    goal: DivideArea
    event: patrol
    area_param: area
    name_param: area_id
    capability: AreaDivisionAlgorithm           # 0 with --no-divide
    workers: Patroller                          # one strip per live agent able to patrol

roles:                                          # Table 1: one role per leaf goal
  - id: UserInteraction
    requires: [UserInterface]
    achieves: {InteractWithUser: 1.0}
  - id: AreaDivider
    requires: [Communication, AreaDivisionAlgorithm]
    achieves: {DivideArea: 1.0}
  - id: Patroller
    requires: [Communication, Movement, SuspiciousObjectDetection]
    achieves: {PatrolArea: 1.0}
  - id: MachineIdentifier
    requires: [Communication, Movement, ExplosiveDeviceDetection]
    achieves: {MachineIdentification: 1.0}
  - id: HumanIdentifier
    requires: [Communication, HumanIdentificationDisplay]
    achieves: {HumanIdentification: 1.0}
  - id: Defuser
    requires: [Communication, Movement, ExplosiveDeviceDetection, ExplosiveDeviceDisposal]
    achieves: {DefuseIED: 1.0}

agent_types:                                    # Table 3; playable roles follow from these
  - id: Laptop
    description: the operator's laptop or hand-held computer
    possesses: {Communication: 1.0, UserInterface: 1.0, AreaDivisionAlgorithm: 1.0, HumanIdentificationDisplay: 1.0}
  - id: Patroller
    description: a P3-AT with a camera
    possesses: {Communication: 1.0, Movement: 1.0, SuspiciousObjectDetection: 1.0}
  - id: Identifier
    description: a P3-AT with a camera and an explosive-trace detector
    possesses: {Communication: 1.0, Movement: 1.0, ExplosiveDeviceDetection: 1.0}
  - id: Defuser
    description: a P3-AT with an explosive-trace detector and a gripper
    possesses: {Communication: 1.0, Movement: 1.0, ExplosiveDeviceDetection: 1.0, ExplosiveDeviceDisposal: 1.0}

policies:
  assignment:                                   # no limit on goals per agent; an agent may play several roles
    one_role_per_agent: false
  reorganization:
    least_workload: true                        # section 4: new goals go to the agent with the fewest assignments;
                                                # an agent that recovers (comes back, a capability improves) or the
                                                # operator's `reorganize full` rebalances: goals taken over while it
                                                # was away go back to it when its potential is within 10 % of the
                                                # holder's (balance_tolerance; services/reorg/README.md)
    stability: true
    on_change: partial
  behavioural:
    - {on: unassignable, action: escalate}      # tell the operator when no live agent can pursue a goal
    - {on: agent_lost, action: log}
