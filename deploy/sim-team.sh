#!/usr/bin/env bash
# The IED team in simulation, live: cadre-sim (a world of config/worlds/, default ied-lab), three
# cadre-reorgd replicas, one cadre-bridge per robot of the world and the operator as
# `cadre-console --script` (the laptop agent), all on the loopback DDS config. Every bridge plans on
# the world's own map (--map; the pallet the faults add to the simulated world is not on it). The
# operator asks to monitor the world's area; the team divides it, patrols, identifies what the
# cameras find and carries the IEDs to the safe zone. On the way (simulated seconds after the
# operator's monitor): a camera is blacked out (20 s, until 70 s; at 80 s the operator asks for a
# full reorganization, which gives the patroller its share again), a patroller's bridge is killed
# (kill -9, 45 s) and then the leader replica (the Raft leader, 90 s; the other two elect a new one),
# and a pallet that is not on the robots' map lies across a patrol strip (ied-lab and sim11).
# Prints one line per thing that happens; ends when every IED of the world is disposed in the safe
# zone, or after SECONDS of real time; then the mission report (cadre-mission-report: IEDs disposed,
# inert objects identified, duplicate reports merged, goals lost, reorganization latencies, where
# each robot's time went, each process's CPU and memory).
# Usage: deploy/sim-team.sh [options] [SECONDS] (default 300); --help.
#   --world NAME|FILE   a world of config/worlds/ (ied-lab: 5 robots, sim11: Figure 7's 11) or a file
#   --time-scale S      the simulator runs S times faster than real time, and the bridges keep their
#                       timing rules in its time (cadre-bridge --time-scale; default 1; the demo uses 3)
#   --camera-hz R       every camera's frame rate in simulated time (default the world's, 5 Hz,
#                       lowered so that all cameras together send at most 50 frames per real
#                       second: cadre-sim renders them in one thread; sim11 at 3x: 1.5 Hz)
#   --no-faults         no blackout, no kills, no pallet
#   --report-json FILE  the report's summary as one JSON document (the system tests read it)
#   --jsonl FILE        the whole timeline as JSON Lines;  --png FILE  a picture of the run
#   --interactive       the timeline goes to $CADRE_SIM_DIR/timeline.txt, an interactive cadre-console
#                       (an observer) is attached, and the team runs until you `quit` it
# Its robots' ids name their robot file (patroller-2 -> config/robots/patroller.yaml; copied with
# the world's safe zone), their devices which simulated devices the bridge gets.
# Needs a build (deploy/bootstrap.sh). Logs stay in $CADRE_SIM_DIR (default a new /tmp folder);
# $CADRE_ORG overrides the organization file (config/organizations/ied.yaml), $CADRE_DDS_DOMAIN
# the DDS domain, $CADRE_BASE_PORT the simulator's first TCP port (the system tests set them).
# Exit: 0 every IED disposed (or --interactive), 1 not within SECONDS, 2 bad usage.
set -euo pipefail
{   # read to the end before it runs: editing the file while a run goes on does not change that run
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CADRE_BUILD_DIR:-$here/build}
usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }
world=ied-lab scale=1 faults=true interactive=false report_json="" jsonl="" png="" camera_hz=""
need() { [ "$2" -ge 2 ] || { echo "sim-team.sh: $1 needs a value" >&2; exit 2; }; }
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) usage; exit 0 ;;
    --world) need "$1" $#; world=$2; shift 2 ;;
    --world=*) world=${1#--world=}; shift ;;
    --time-scale) need "$1" $#; scale=$2; shift 2 ;;
    --camera-hz) need "$1" $#; camera_hz=$2; shift 2 ;;
    --no-faults) faults=false; shift ;;
    --report-json) need "$1" $#; report_json=$2; shift 2 ;;
    --jsonl) need "$1" $#; jsonl=$2; shift 2 ;;
    --png) need "$1" $#; png=$2; shift 2 ;;
    --interactive) interactive=true; shift ;;
    -*) echo "sim-team.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) break ;;
  esac
done
seconds=${1:-300}
[[ $seconds =~ ^[0-9]+$ ]] || { echo "sim-team.sh: SECONDS must be a whole number" >&2; exit 2; }
[[ $scale =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "sim-team.sh: --time-scale must be a number" >&2; exit 2; }
scale_milli=$(awk -v s="$scale" 'BEGIN { printf "%d", s * 1000 }')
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
# The monitored area: the world's area polygon as "x,y x,y ..." (the console's polygon syntax).
area=$(sed -n 's/^area: *\[\(.*\)\] *$/\1/p' "$world_file" | tr -d ' []' | sed 's/,\([^,]*\),/,\1 /g')
# The safe zone's bounding box centre and the radius the defuser aims inside (robot files' safe_zone).
safe=$(sed -n 's/^safe_zone: *\[\(.*\)\] *$/\1/p' "$world_file" | tr -d ' []' | tr ',' '\n' |
  awk 'NR % 2 { x[++n] = $1; next } { y[n] = $1 } END {
    a = x[1]; b = x[1]; c = y[1]; d = y[1]
    for (i = 2; i <= n; i++) { if (x[i] < a) a = x[i]; if (x[i] > b) b = x[i]; if (y[i] < c) c = y[i]; if (y[i] > d) d = y[i] }
    r = (b - a < d - c ? b - a : d - c) / 2 * 0.8; if (r > 1.0) r = 1.0
    printf "%g %g %g\n", (a + b) / 2, (c + d) / 2, r }')
read -r safe_x safe_y safe_r <<< "$safe"
ieds=$(grep -c 'kind: ied' "$world_file" || true)
patrollers=$(awk '$1 ~ /^patroller-/ && $5 ~ /camera/ {print $1}' <<< "$robots")
cameras=0   # the cameras the bridges get (below: only robots with a Patroller behaviour)
while read -r id _ _ _ devs; do
  case ",$devs," in *,camera,*) grep -q '^  Patroller:' "$here/config/robots/${id%-*}.yaml" 2>/dev/null && cameras=$(( cameras + 1 )) ;; esac
done <<< "$robots"
world_hz=$(sed -n 's/^camera:.*rate_hz: *\([0-9.]*\).*/\1/p' "$world_file"); world_hz=${world_hz:-5}
if [ -z "$camera_hz" ]; then
  camera_hz=$(awk -v w="$world_hz" -v n="$cameras" -v s="$scale" 'BEGIN { r = w; if (n > 0 && n * r * s > 50) r = 50 / (n * s); printf "%.2f", r }')
fi
dir=${CADRE_SIM_DIR:-$(mktemp -d /tmp/cadre-sim-team.XXXXXX)}
mkdir -p "$dir" "$dir/robots"
rm -f "$dir/timeline.tsv" "$dir/sim.in" "$dir/sim.out"
export CYCLONEDDS_URI="file://$here/config/cyclonedds/loopback.xml"
domain=${CADRE_DDS_DOMAIN:-$(( 100 + $$ % 100 ))}
port=${CADRE_BASE_PORT:-$(( 30000 + $$ % 1000 * 16 ))}   # robot i: port + i (at most 16 robots)
org=${CADRE_ORG:-$here/config/organizations/ied.yaml}
pids=()
# Also every other child (the `tail -F` of each follow pipeline outlives the rest of its pipeline).
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; pkill -P $$ 2>/dev/null || true; wait 2>/dev/null || true; }
trap cleanup EXIT
# Real ms since the team started, without a fork (bash 5's EPOCHREALTIME, microseconds): the
# follow pipelines stamp every log line they pass on, and 11 bridges log a lot.
now_us() { local t=${EPOCHREALTIME/[.,]/}; echo "$t"; }
t0=$(now_us)
ms() { local t=${EPOCHREALTIME/[.,]/}; REPLY=$(( (10#$t - 10#$t0) / 1000 )); }
# One timeline entry: "MS<TAB>SOURCE<TAB>TEXT" in timeline.tsv (real ms since the team started),
# and a readable line on stdout (or timeline.txt with --interactive).
# note: the same, only in timeline.tsv (what is too chatty to read live: replans, each replica's
# copy of an object report).
note() { ms; printf '%s\t%s\t%s\n' "$REPLY" "$1" "$2" >> "$dir/timeline.tsv"; }
say() {
  local src=$1; shift
  ms; local t=$REPLY
  printf '%s\t%s\t%s\n' "$t" "$src" "$*" >> "$dir/timeline.tsv"
  local line; printf -v line '%4d.%ds  [%s] %s' $(( t / 1000 )) $(( t % 1000 / 100 )) "$src" "$*"
  if $interactive; then echo "$line" >> "$dir/timeline.txt"; else echo "$line"; fi
}
# Follows a log file: a timeline entry per line matching PATTERN, printed unless it matches QUIET.
follow() {
  local name=$1 file=$2 pattern=$3 quiet=${4:-^$}
  tail -n +1 -F "$file" 2>/dev/null | grep --line-buffered -E "$pattern" | while IFS= read -r line; do
    if [[ $line =~ $quiet ]]; then note "$name" "$line"; else say "$name" "$line"; fi
  done &
  pids+=($!)
}

# The obstacle that is not on the robots' map: with the faults, the simulator gets a copy of the
# world with a pallet across a patrol strip (the lab: the first strip, north of inert-1; sim11: the
# first two strips), while the bridges plan on the world file itself (--map), which lacks it.
sim_world=$world_file
if $faults; then
  case $world_name in
    ied-lab) pallet="[[1.5, 8], [5.5, 8], [5.5, 8.6], [1.5, 8.6]]" ;;
    sim11) pallet="[[3, 16], [9, 16], [9, 16.6], [3, 16.6]]" ;;
    *) pallet="" ;;
  esac
  if [ -n "$pallet" ]; then
    sim_world=$dir/world-with-pallet.yaml
    if grep -q '^obstacles:' "$world_file"; then
      sed "/^obstacles:/a\  - {id: pallet, polygon: $pallet, on_map: false}   # sim-team.sh: not on the robots' map" "$world_file" > "$sim_world"
    else
      { cat "$world_file"; echo "obstacles:"; echo "  - {id: pallet, polygon: $pallet, on_map: false}"; } > "$sim_world"
    fi
  fi
fi

# Robot files with this world's map and safe zone (the shipped ones name the lab's).
for f in "$here"/config/robots/*.yaml; do
  sed -e "s|^safe_zone:.*|safe_zone: {center: [$safe_x, $safe_y], radius: $safe_r}   # $world_name's safe zone (sim-team.sh)|" \
      -e "s|^\( *map:\).*|\1 $world_file|" "$f" > "$dir/robots/$(basename "$f")"
done

mkfifo "$dir/sim.in"
sleep 100000 > "$dir/sim.in" & pids+=($!)
"$build/robot_bridge/sim/app/cadre-sim" --world "$sim_world" --run-dir "$dir/sim" --time-scale "$scale" --camera-rate-hz "$camera_hz" \
  --base-port "$port" --status-ms 1000 < "$dir/sim.in" > "$dir/sim.out" 2> "$dir/sim.err" & pids+=($!)
sim_pid=$!
until grep -q '^ready' "$dir/sim.out" 2>/dev/null; do sleep 0.05; done
say sim "ready: world $world_name ($ieds IEDs, $(grep -c 'kind: inert' "$world_file" || true) inert look-alikes, $(grep -c "on_map: *false" "$sim_world" || true) obstacles not on the map, $(grep -c . <<< "$robots") robots), time scale $scale, cameras at $camera_hz Hz; logs in $dir"
sim() { echo "$*" > "$dir/sim.in"; }

# Three replicas: one Raft cluster (r1, r2, r3), each with its own journal.
declare -A replica_pid
for id in r1 r2 r3; do
  "$build/services/reorg/app/cadre-reorgd" --org "$org" --replica-id "$id" --replicas r1,r2,r3 \
    --journal "$dir/$id.db" --domain "$domain" 2> "$dir/$id.err" & pids+=($!)
  replica_pid[$id]=$!
  disown $!
  follow "$id" "$dir/$id.err" 'is leader in term|no longer leader|installed a snapshot|notice |object report' '^object report|^notice'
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
  [ -r "$dir/robots/$cfg.yaml" ] || { echo "sim-team.sh: robot $id: no config/robots/$cfg.yaml" >&2; exit 2; }
  devices=(--camera none --can none)
  # A camera only for a robot whose bridge has a Patroller behaviour (its robot file configures the
  # role): sim11's identifier and defuser carry cameras in the world (the team file gives them
  # SuspiciousObjectDetection), but with the capability the service hands them patrol strips their
  # bridges cannot drive ("cannot pursue goal N: this robot has no behaviour for role 'Patroller'"),
  # and those strips are never searched.
  if grep -q '^  Patroller:' "$dir/robots/$cfg.yaml"; then
    case ",$devs," in *,camera,*) devices[1]="sim:$dir/sim/$id.camera" ;; esac
  fi
  case ",$devs," in *,trace_detector,*|*,gripper,*) devices[3]="sim:$dir/sim/$id.can" ;; esac
  "$build/robot_bridge/app/cadre-bridge" --robot "$dir/robots/$cfg.yaml" --org "$org" --id "$id" \
    --map "$world_file" --base "127.0.0.1:$(( port + i ))" --start-pose "$x,$y,$theta" \
    --state-file "$dir/$id.outbox.json" --domain "$domain" --time-scale "$scale" "${devices[@]}" 2> "$dir/$id.err" & pids+=($!)
  bridge_pid[$id]=$!
  disown $!
  follow "$id" "$dir/$id.err" 'started goal|stopped goal|event [0-9]+|achieved|failed|cannot|replanned|recovery|possesses ' \
    'replanned|possesses '
  i=$(( i + 1 ))
done <<< "$robots"

# The area divider counts the patrollers whose cameras work: wait (at most 20 s) until all do.
want=$(grep -c . <<< "$patrollers" || true)
for _ in $(seq 100); do
  n=0; for p in $patrollers; do grep -q 'SuspiciousObjectDetection=1.00' "$dir/$p.err" && n=$(( n + 1 )); done
  (( n >= want )) && break; sleep 0.2
done
# The operator: cadre-console --script as the laptop agent (InteractWithUser, HumanIdentification,
# AreaDivider): it waits for the InteractWithUser goal, tasks the team and stays on line.
# With the faults: once the black camera sees again, the operator asks for a full reorganization
# (the service does not hand a recovered patroller its areas back by itself).
reorg_at=""
if $faults; then reorg_at=$(awk -v s="$scale" 'BEGIN { printf "%d", 80 * 1000 / s }'); fi
{
  echo "# The operator of sim-team.sh: task the team with the world's area, then stay (the laptop agent)."
  echo "wait InteractWithUser 1"
  echo "monitor $area"
  if [ -n "$reorg_at" ]; then echo "sleep $reorg_at"; echo "reorganize full"; fi
  for _ in $(seq 144); do echo "sleep 600000"; done
} > "$dir/operator.script"
"$build/operator_console/app/cadre-console" --org "$org" --agent --id laptop --domain "$domain" --wait-ms 60000 \
  --script "$dir/operator.script" > "$dir/operator.out" 2> "$dir/operator.err" & pids+=($!)
operator_pid=$!
until grep -q "applied .*'monitor" "$dir/operator.out" 2>/dev/null; do
  kill -0 $operator_pid 2>/dev/null || { say operator "cadre-console ended: $(cat "$dir/operator.err")"; exit 1; }
  sleep 0.1
done
say operator "monitor $area (cadre-console --script $dir/operator.script)"
ms; t_monitor=$REPLY
if [ -n "$reorg_at" ]; then
  # The console prints "applied #N 'reorganize full'" when the service took it.
  tail -n +1 -F "$dir/operator.out" 2>/dev/null | grep --line-buffered -E "applied .*'reorganize" |
    while IFS= read -r line; do say operator "reorganize full (after the camera is back)"; done & pids+=($!)
fi

# The faults, at simulated seconds after the monitor.
blackout=${patrollers#*$'\n'}; blackout=${blackout#*$'\n'}; blackout=${blackout%%$'\n'*}   # the third patroller
victim=patroller-2
schedule=()
if $faults; then
  schedule=("20 blackout" "45 kill-patroller" "70 unblackout" "90 kill-leader")
fi
interactive_pid=""
if $interactive; then
  echo "The team runs (time scale $scale); its timeline: $dir/timeline.txt. 'quit' ends it all."
  "$build/operator_console/app/cadre-console" --org "$org" --no-agent --domain "$domain" </dev/tty >/dev/tty 2>&1 & interactive_pid=$!
fi
done_all=false
next=0
while ms; (( REPLY < seconds * 1000 )); do
  sleep 0.5
  if [ -n "$interactive_pid" ] && ! kill -0 "$interactive_pid" 2>/dev/null; then break; fi
  ms; sim_elapsed=$(( (REPLY - t_monitor) * scale_milli / 1000000 ))
  if (( next < ${#schedule[@]} )); then
    read -r at what <<< "${schedule[$next]}"
    if (( sim_elapsed >= at )); then
      next=$(( next + 1 ))
      case $what in
        blackout) [ -n "$blackout" ] && say fault "blackout: $blackout's camera is black"; sim "blackout $blackout" ;;
        unblackout) [ -n "$blackout" ] && say fault "unblackout: $blackout's camera sees again"; sim "unblackout $blackout" ;;
        kill-patroller)
          if [ -n "${bridge_pid[$victim]:-}" ]; then say fault "kill -9 $victim's bridge"; kill -9 "${bridge_pid[$victim]}"; fi ;;
        kill-leader)
          id="" term=""
          read -r id term < <(leader) || true
          if [ -n "$id" ]; then say fault "kill -9 the leader replica $id (term $term)"; kill -9 "${replica_pid[$id]}"
          else say fault "no leader to kill"; fi ;;
      esac
    fi
  fi
  last=$(tail -n 1 "$dir/sim.out")
  n=$(grep -o '"kind":"ied","state":"disposed"' <<< "$last" | grep -c . || true)
  if [ -z "$interactive_pid" ] && (( n >= ieds )); then say sim "every IED ($ieds) is disposed in the safe zone"; done_all=true; break; fi
done
$done_all || [ -n "$interactive_pid" ] || say sim "not every IED disposed within $seconds s"
[ -z "$interactive_pid" ] || wait "$interactive_pid" || true
# What each process costs: CPU time over its life, and its resident memory (peak and now).
hz=$(getconf CLK_TCK)
cost() {
  local name=$1 pid=$2 st
  [ -r "/proc/$pid/stat" ] || return 0
  read -r -a st < <(sed 's/^.*) //' "/proc/$pid/stat")
  local cpu=$(( (st[11] + st[12]) * 1000 / hz ))
  local life=$(( $(awk '{ printf "%d", $1 * 1000 }' /proc/uptime) - st[19] * 1000 / hz ))
  local rss hwm
  rss=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status"); hwm=$(awk '/VmHWM/ {print $2}' "/proc/$pid/status")
  printf '%s\t%s\t%s\t%s\t%s\n' "$name" "$cpu" "$life" "$rss" "$hwm" >> "$dir/cost.tsv"
}
rm -f "$dir/cost.tsv"
for id in "${!bridge_pid[@]}"; do cost "$id" "${bridge_pid[$id]}"; done
for id in r1 r2 r3; do cost "$id" "${replica_pid[$id]}"; done
cost cadre-sim "$sim_pid"
cost operator "$operator_pid"
# The service's goals and objects as the console sees them, for the report.
"$build/operator_console/app/cadre-console" --org "$org" --domain "$domain" --wait-ms 10000 --json \
  --exec "goals; objects; assignments" > "$dir/views.jsonl" 2> "$dir/views.err" || true
report=("$build/robot_bridge/sim/app/cadre-mission-report" --world "$sim_world" --run-dir "$dir" --time-scale "$scale")
[ -z "$report_json" ] || report+=(--summary-json "$report_json")
[ -z "$jsonl" ] || report+=(--jsonl "$jsonl")
[ -z "$png" ] || report+=(--png "$png")
"${report[@]}" || true
$done_all || [ -n "$interactive_pid" ]
}; exit
