# cadre-plan and cadre-reorgd
