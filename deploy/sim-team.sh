#!/usr/bin/env bash
# The IED team in simulation, live: cadre-sim (config/worlds/ied-lab.yaml), three cadre-reorgd
# replicas, one cadre-bridge per robot and a stand-in for the operator's laptop, all on the
# loopback DDS config. The operator asks to monitor the area; the team divides it, patrols,
# identifies what the cameras find and carries IEDs to the safe zone. Part-way through a
# patroller is killed (kill -9) and then the leader replica (the Raft leader; the other two elect a
# new one): the team reorganizes each time.
# Prints one line per thing that happens; ends when an IED is in the safe zone or after SECONDS.
# Usage: deploy/sim-team.sh [SECONDS] (default 300). Measured (load average 5, 20:53): the first IED
# found at 50-90 s, identified as an IED at 88 s, carried towards the safe zone from then on and
# still on the way at 240 s: robots drive at 0.25-0.4 m/s across a 20 m area.
# Needs a build (deploy/bootstrap.sh). Logs stay in $CADRE_SIM_DIR (default a new /tmp folder).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CADRE_BUILD_DIR:-$here/build}
seconds=${1:-300}
dir=${CADRE_SIM_DIR:-$(mktemp -d /tmp/cadre-sim-team.XXXXXX)}
mkdir -p "$dir"
export CYCLONEDDS_URI="file://$here/config/cyclonedds/loopback.xml"
domain=$(( 100 + $$ % 100 ))
port=$(( 30000 + $$ % 1000 * 8 ))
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
"$build/robot_bridge/sim/app/cadre-sim" --world "$here/config/worlds/ied-lab.yaml" --run-dir "$dir/sim" \
  --base-port "$port" --status-ms 1000 < "$dir/sim.in" > "$dir/sim.out" 2> "$dir/sim.err" & pids+=($!)
until grep -q '^ready' "$dir/sim.out" 2>/dev/null; do sleep 0.2; done
say "cadre-sim: world ied-lab (20 x 20 m, 2 IEDs, 2 inert look-alikes), 5 robots; logs in $dir"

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
for r in patroller-1:patroller:1 patroller-2:patroller:2 patroller-3:patroller:3 identifier-1:identifier:4 defuser-1:defuser:5; do
  IFS=: read -r id cfg x <<< "$r"
  devices=()
  case $cfg in
    patroller) devices=(--camera "sim:$dir/sim/$id.camera") ;;
    identifier) devices=(--camera none --can "sim:$dir/sim/$id.can") ;;
    defuser) devices=(--can "sim:$dir/sim/$id.can") ;;
  esac
  "$build/robot_bridge/app/cadre-bridge" --robot "$here/config/robots/$cfg.yaml" --org "$org" --id "$id" \
    --base "127.0.0.1:$(( port + i ))" --start-pose "$x,1,1.5708" --state-file "$dir/$id.outbox.json" \
    --domain "$domain" "${devices[@]}" 2> "$dir/$id.err" & pids+=($!)
  bridge_pid[$id]=$!
  disown $!
  follow "$id" "$dir/$id.err" 'started goal|stopped goal|event [0-9]+|achieved|failed|cannot'
  i=$(( i + 1 ))
done
"$build/robot_bridge/test_agent/cadre-test-agent" --id laptop --types Laptop \
  --possesses Communication=1,UserInterface=1,HumanIdentificationDisplay=1 --domain "$domain" \
  --state-dir "$dir/state" < "$dir/laptop.in" > "$dir/laptop.out" 2> "$dir/laptop.err" & pids+=($!)

until grep -q 'InteractWithUser' "$dir/laptop.out" 2>/dev/null; do sleep 0.2; done
# The area divider counts the patrollers whose cameras work: wait (at most 20 s) until all do.
for _ in $(seq 100); do
  n=0; for p in 1 2 3; do grep -q 'SuspiciousObjectDetection=1.00' "$dir/patroller-$p.err" && n=$(( n + 1 )); done
  (( n == 3 )) && break; sleep 0.2
done
goal=$(awk '/InteractWithUser/ {print $2; exit}' "$dir/laptop.out")
say "operator: monitor the area (0,0)-(20,20)"
echo "event monitor $goal area=0,0;20,0;20,20;0,20" > "$dir/laptop.in"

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
