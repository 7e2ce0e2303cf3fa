, Patrol]}
