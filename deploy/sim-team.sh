#!/usr/bin/env bash
# The IED team in simulation, live: cadre-sim (a world of config/worlds/, default ied-lab), three
# cadre-reorgd replicas, one cadre-bridge per robot of the world and a stand-in for the operator's
# laptop, all on the loopback DDS config. Every bridge plans on the world's own map (--map). The
# operator asks to monitor the world's area; the team divides it, patrols, identifies what the
# cameras find and carries IEDs to the safe zone. Part-way through a patroller is killed (kill -9)
# and then the leader replica (the Raft leader; the other two elect a new one): the team
# reorganizes each time.
# Prints one line per thing that happens; ends when an IED is in the safe zone or after SECONDS.
# Usage: deploy/sim-team.sh [--world NAME|FILE] [SECONDS] (default ied-lab, 300 s); --help.
# NAME is a world of config/worlds/ (ied-lab: 5 robots, sim11: Figure 7's 11 robots); its robots'
# ids name their robot file (patroller-2 -> config/robots/patroller.yaml), their devices which
# simulated devices the bridge gets. Measured on ied-lab (load average 5, 20:53): the first IED
# found at 50-90 s, identified as an IED at 88 s, carried towards the safe zone from then on and
# still on the way at 240 s: robots drive at 0.25-0.4 m/s across a 20 m area.
# Needs a build (deploy/bootstrap.sh). Logs stay in $CADRE_SIM_DIR (default a new /tmp folder).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CADRE_BUILD_DIR:-$here/build}
usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }
world=ied-lab
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) usage; exit 0 ;;
    --world) [ $# -ge 2 ] || { echo "sim-team.sh: --world needs a name or a file" >&2; exit 2; }; world=$2; shift 2 ;;
    --world=*) world=${1#--world=}; shift ;;
    -*) echo "sim-team.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) break ;;
  esac
done
seconds=${1:-300}
case $world in
  */*|*.yaml) world_file=$world ;;
  *) world_file=$here/config/worlds/$world.yaml ;;
esac
[ -r "$world_file" ] || { echo "sim-team.sh: no world file $world_file" >&2; exit 2; }
world_file=$(cd "$(dirname "$world_file")" && pwd)/$(basename "$world_file")
world_name=$(sed -n 's/^world: *\([^ #]*\).*/\1/p' "$world_file")
# The world's robots, one "ID X Y THETA_RAD DEVICES" line each (devices comma-separated), in the
# world file's order (cadre-sim serves robot i on base port + i).
robots=$(sed -n 's/^ *- *{ *id: *\([^ ,]*\), *start: *\[ *\([^],]*\), *\([^],]*\), *\([^]]*\)\], *devices: *\[\([^]]*\)\].*/\1 \2 \3 \4 \5/p' "$world_file" |
  awk '{ d = ""; for (i = 5; i <= NF; i++) d = d $i; gsub(/ /, "", d); printf "%s %s %s %.6f %s\n", $1, $2, $3, $4 * 3.14159265358979 / 180, d }')
[ -n "$robots" ] || { echo "sim-team.sh: $world_file lists no robots" >&2; exit 2; }
# The monitored area: the world's area polygon as x,y;x,y;...
area=$(sed -n 's/^area: *\[\(.*\)\] *$/\1/p' "$world_file" | tr -d ' []' | sed 's/,\([^,]*\),/,\1;/g')
patrollers=$(awk '$1 ~ /^patroller-/ && $5 ~ /camera/ {print $1}' <<< "$robots")
dir=${CADRE_SIM_DIR:-$(mktemp -d /tmp/cadre-sim-team.XXXXXX)}
mkdir -p "$dir"
export CYCLONEDDS_URI="file://$here/config/cyclonedds/loopback.xml"
domain=$(( 100 + $$ % 100 ))
port=$(( 30000 + $$ % 1000 * 16 ))   # robot i: port + i (at most 16 robots)
org="$here/config/organizations/ied.yaml"
pids=()
# Also every other child (the `tail -F` of each follow pipeline outlives the rest of its pipeline).
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; pkill -P $$ 2>/dev/null || true; wait 2>/dev/null || true; }
trap cleanup EXIT
t0=$(date +%s)
say() { printf '%5ss  %s\n' "$(( $(date +%s) - t0 ))" "$*"; }
# Follows a log file, prefixing the lines that tell the story.
follow() {
  local name=$1 file=$2 pattern=$3
  tail -n +1 -F "$file" 2>/dev/null | grep --line-buffered -E "$pattern" | while IFS= read -r line; do say "[$name] $line"; done &
  pids+=($!)
}

mkfifo "$dir/sim.in" "$dir/laptop.in"
sleep 100000 > "$dir/sim.in" & pids+=($!)
sleep 100000 > "$dir/laptop.in" & pids+=($!)
"$build/robot_bridge/sim/app/cadre-sim" --world "$world_file" --run-dir "$dir/sim" \
  --base-port "$port" --status-ms 1000 < "$dir/sim.in" > "$dir/sim.out" 2> "$dir/sim.err" & pids+=($!)
until grep -q '^ready' "$dir/sim.out" 2>/dev/null; do sleep 0.2; done
say "cadre-sim: world $world_name ($(grep -c 'kind: ied' "$world_file") IEDs, $(grep -c 'kind: inert' "$world_file") inert look-alikes, $(grep -c . <<< "$robots") robots), each bridge on its map; logs in $dir"

# Three replicas: one Raft cluster (r1, r2, r3), each with its own journal.
declare -A replica_pid
for id in r1 r2 r3; do
  "$build/services/reorg/app/cadre-reorgd" --org "$org" --replica-id "$id" --replicas r1,r2,r3 \
    --journal "$dir/$id.db" --domain "$domain" 2> "$dir/$id.err" & pids+=($!)
  replica_pid[$id]=$!
  disown $!
  follow "$id" "$dir/$id.err" 'is leader in term|no longer leader|installed a snapshot|notice (agent_lost|unassignable)'
done
# The replica that leads now: the one that logged the highest "is leader in term N" and still
# runs; prints "ID TERM", or nothing when none did.
leader() {
  local best="" term=0 id t
  for id in r1 r2 r3; do
    kill -0 "${replica_pid[$id]}" 2>/dev/null || continue
    t=$(sed -n 's/^replica [^ ]* is leader in term \([0-9]*\).*/\1/p' "$dir/$id.err" | tail -n 1)
    if [ -n "$t" ] && (( t > term )); then best=$id term=$t; fi
  done
  if [ -n "$best" ]; then echo "$best $term"; fi
}

declare -A bridge_pid
i=0
while read -r id x y theta devs; do
  cfg=${id%-*}
  [ -r "$here/config/robots/$cfg.yaml" ] || { echo "sim-team.sh: robot $id: no config/robots/$cfg.yaml" >&2; exit 2; }
  devices=(--camera none --can none)
  case ",$devs," in *,camera,*) devices[1]="sim:$dir/sim/$id.camera" ;; esac
  case ",$devs," in *,trace_detector,*|*,gripper,*) devices[3]="sim:$dir/sim/$id.can" ;; esac
  "$build/robot_bridge/app/cadre-bridge" --robot "$here/config/robots/$cfg.yaml" --org "$org" --id "$id" \
    --map "$world_file" --base "127.0.0.1:$(( port + i ))" --start-pose "$x,$y,$theta" \
    --state-file "$dir/$id.outbox.json" --domain "$domain" "${devices[@]}" 2> "$dir/$id.err" & pids+=($!)
  bridge_pid[$id]=$!
  disown $!
  follow "$id" "$dir/$id.err" 'started goal|stopped goal|event [0-9]+|achieved|failed|cannot|camera: object'
  i=$(( i + 1 ))
done <<< "$robots"
"$build/robot_bridge/test_agent/cadre-test-agent" --id laptop --types Laptop \
  --possesses Communication=1,UserInterface=1,HumanIdentificationDisplay=1 --domain "$domain" \
  --state-dir "$dir/state" < "$dir/laptop.in" > "$dir/laptop.out" 2> "$dir/laptop.err" & pids+=($!)

until grep -q 'InteractWithUser' "$dir/laptop.out" 2>/dev/null; do sleep 0.2; done
# The area divider counts the patrollers whose cameras work: wait (at most 20 s) until all do.
want=$(grep -c . <<< "$patrollers" || true)
for _ in $(seq 100); do
  n=0; for p in $patrollers; do grep -q 'SuspiciousObjectDetection=1.00' "$dir/$p.err" && n=$(( n + 1 )); done
  (( n >= want )) && break; sleep 0.2
done
goal=$(awk '/InteractWithUser/ {print $2; exit}' "$dir/laptop.out")
say "operator: monitor the area $area"
echo "event monitor $goal area=$area" > "$dir/laptop.in"

# The operator's console in batch mode shows the team's state now and then.
console() {
  echo "----- cadre-console --exec \"$1\" -----"
  "$build/operator_console/app/cadre-console" --domain "$domain" --wait-ms 3000 --exec "$1" || true
  echo "-----"
}
killed_patroller=false killed_primary=false shown=false
while (( $(date +%s) - t0 < seconds )); do
  sleep 1
  elapsed=$(( $(date +%s) - t0 ))
  if ! $shown && (( elapsed >= seconds / 4 )); then console "assignments; map"; shown=true; fi
  if ! $killed_patroller && (( elapsed >= seconds / 3 )); then
    say "fault: kill -9 patroller-2's bridge"; kill -9 "${bridge_pid[patroller-2]}"; killed_patroller=true
  fi
  if ! $killed_primary && (( elapsed >= seconds / 2 )); then
    id="" term=""
    read -r id term < <(leader) || true
    if [ -n "$id" ]; then
      say "fault: kill -9 the leader replica $id (term $term)"; kill -9 "${replica_pid[$id]}"
    else
      say "fault: no leader to kill"
    fi
    killed_primary=true
  fi
  if grep -q '"state":"disposed"' <(tail -n 1 "$dir/sim.out"); then say "an IED is in the safe zone"; break; fi
done
# What each bridge costs: CPU time over its life, and its resident memory now.
hz=$(getconf CLK_TCK)
for id in "${!bridge_pid[@]}"; do
  pid=${bridge_pid[$id]}
  [ -r "/proc/$pid/stat" ] || continue
  read -r -a st < <(sed 's/^.*) //' "/proc/$pid/stat")
  cpu=$(( (st[11] + st[12]) * 1000 / hz ))
  life=$(( ( $(cut -d' ' -f1 /proc/uptime | tr -d .) * 10 ) - st[19] * 1000 / hz ))
  rss=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
  say "cost: $id CPU $(( cpu * 100 / (life > 0 ? life : 1) ))% of a core over $(( life / 1000 )) s, RSS $(( rss / 1024 )) MB"
done
last=$(tail -n 1 "$dir/sim.out")
say "end: $(grep -o '"id":"ied-[0-9]*","kind":"ied","state":"[a-z_]*"' <<< "$last" | sed 's/"id":"\([^"]*\)","kind":"ied","state":"\([^"]*\)"/\1 \2/' | paste -sd, -)"
console "assignments; goals"
