team: t
organization: ied
agents:
  - {id: p1, types: [Patroler], possesses: {Movment: 1.5}}
  - {id: p1, types: [], colour: red}
  - "just a string"
