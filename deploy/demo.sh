#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (deploy/bootstrap.sh), builds cadre and runs the main job:
# the paper's IED team through its two experiments with cadre-plan (section 5's lab run and
# Figure 7's eleven-robot simulation), then the same team live in simulation until every IED is
# disposed in the safe zone (deploy/sim-team.sh: cadre-sim at 3x real time, three cadre-reorgd
# replicas in one Raft cluster, a cadre-bridge per robot planning on the world's map, the operator
# as `cadre-console --script`; on the way a camera is blacked out, a patroller and then the leader
# replica are killed, and an obstacle that is not on the map stands in a patrol strip). It prints
# the timeline as it happens and ends with the mission report (IEDs disposed, inert objects
# identified, duplicate reports merged, goals lost, reorganization latencies, where each robot's
# time went).
# Usage: deploy/demo.sh [options] [SECONDS: the live run's bound in real time, 300]
#   --world ied-lab|sim11|FILE  the live run's world (default ied-lab; sim11: Figure 7's 11 robots)
#   --time-scale S              simulated seconds per real second, for cadre-sim and every cadre-bridge (default 3)
#   --png FILE, --jsonl FILE    also write a picture of the run / its timeline as JSON Lines
#   --interactive               leave the team running and attach an interactive cadre-console
#   --json                      cadre-plan's output as JSON
#   --live-only                 skip the cadre-plan experiments
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
extra=()
live=()
world=ied-lab
scale=3
plan_runs=true
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    --json) extra=(--json); shift ;;
    --world|--time-scale|--png|--jsonl)
      [ $# -ge 2 ] || { echo "demo.sh: $1 needs a value" >&2; exit 2; }
      if [ "$1" = --world ]; then world=$2; elif [ "$1" = --time-scale ]; then scale=$2; else live+=("$1" "$2"); fi
      shift 2 ;;
    --world=*) world=${1#--world=}; shift ;;
    --interactive) live+=(--interactive); shift ;;
    --live-only) plan_runs=false; shift ;;
    -*) echo "demo.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) break ;;
  esac
done
seconds=${1:-300}
"$here/deploy/bootstrap.sh" "$here/build" >&2
if $plan_runs; then
  plan="$here/build/services/reorg/app/cadre-plan"
  org="$here/config/organizations/ied.yaml"
  echo "##### Paper section 5: the lab run (three patrollers and a laptop) #####"
  "$plan" --org "$org" --team "$here/config/teams/lab.yaml" --scenario "$here/config/scenarios/lab-run.yaml" "${extra[@]}"
  echo "##### Paper Figure 7: the eleven-robot simulation #####"
  "$plan" --org "$org" --team "$here/config/teams/sim11.yaml" --scenario "$here/config/scenarios/figure7.yaml" "${extra[@]}"
fi
echo "##### The IED team live in simulation (world ${world}, time scale ${scale}, at most ${seconds} s) #####"
exec "$here/deploy/sim-team.sh" --world "$world" --time-scale "$scale" "${live[@]}" "$seconds"
