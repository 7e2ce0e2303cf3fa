#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (deploy/bootstrap.sh), builds cadre and runs the main job:
# the paper's IED team through its two experiments with cadre-plan (section 5's lab run and
# Figure 7's eleven-robot simulation), then the same team live in simulation (deploy/sim-team.sh:
# cadre-sim, three cadre-reorgd replicas in one Raft cluster, five cadre-bridges; a patroller and
# then the leader replica are killed on the way). Usage: deploy/demo.sh [--json] [SECONDS of live simulation, 300]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
extra=()
if [ "${1:-}" = "--json" ]; then extra=(--json); shift; fi
seconds=${1:-300}
"$here/deploy/bootstrap.sh" "$here/build" >&2
plan="$here/build/services/reorg/app/cadre-plan"
org="$here/config/organizations/ied.yaml"
echo "##### Paper section 5: the lab run (three patrollers and a laptop) #####"
"$plan" --org "$org" --team "$here/config/teams/lab.yaml" --scenario "$here/config/scenarios/lab-run.yaml" "${extra[@]}"
echo "##### Paper Figure 7: the eleven-robot simulation #####"
"$plan" --org "$org" --team "$here/config/teams/sim11.yaml" --scenario "$here/config/scenarios/figure7.yaml" "${extra[@]}"
echo "##### The IED team live in simulation (${seconds} s) #####"
"$here/deploy/sim-team.sh" "$seconds"
