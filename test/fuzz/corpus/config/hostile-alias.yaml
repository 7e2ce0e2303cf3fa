scenario: s
steps:
  - &s {achieved: {class: PatrolArea, params: {area: &p [[0, 0], [1, 0], [1, 1], [2, 2]]}}}
  - *s
  - {event: monitor, goal: {class: InteractWithUser}, params: {area: &a [*a, *a]}}
