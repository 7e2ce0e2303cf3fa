#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (deploy/bootstrap.sh), builds cadre and runs the main job:
# the paper's IED team through its two experiments with cadre-plan (section 5's lab run and
# Figure 7's eleven-robot simulation), then the same team live in simulation (deploy/sim-team.sh:
# cadre-sim, three cadre-reorgd replicas in one Raft cluster, a cadre-bridge per robot; a patroller and
# then the leader replica are killed on the way; every bridge plans on the world's map).
# Usage: deploy/demo.sh [--json] [--world ied-lab|sim11|FILE] [SECONDS of live simulation, 300]
# (--world: the live run's world, default ied-lab; sim11 is Figure 7's eleven robots).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
extra=()
world=ied-lab
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    --json) extra=(--json); shift ;;
    --world) [ $# -ge 2 ] || { echo "demo.sh: --world needs a name or a file" >&2; exit 2; }; world=$2; shift 2 ;;
    --world=*) world=${1#--world=}; shift ;;
    -*) echo "demo.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) break ;;
  esac
done
seconds=${1:-300}
"$here/deploy/bootstrap.sh" "$here/build" >&2
plan="$here/build/services/reorg/app/cadre-plan"
org="$here/config/organizations/ied.yaml"
echo "##### Paper section 5: the lab run (three patrollers and a laptop) #####"
"$plan" --org "$org" --team "$here/config/teams/lab.yaml" --scenario "$here/config/scenarios/lab-run.yaml" "${extra[@]}"
echo "##### Paper Figure 7: the eleven-robot simulation #####"
"$plan" --org "$org" --team "$here/config/teams/sim11.yaml" --scenario "$here/config/scenarios/figure7.yaml" "${extra[@]}"
echo "##### The IED team live in simulation (world ${world}, ${seconds} s) #####"
"$here/deploy/sim-team.sh" --world "$world" "$seconds"
