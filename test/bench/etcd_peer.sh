#!/usr/bin/env bash
# etcd_peer.sh: a peer measurement for cadre-reorgd's Raft log. Starts a three-member etcd 3.4
# cluster on loopback only (127.0.0.1; every listen and advertise URL, nothing else), measures
# write commit latency and throughput with sequential puts (etcd_load.py, next to this file) and
# with etcd's own `etcdctl check perf`, prints one summary table (and, with --json, one JSON line
# per client count), stops the members and removes its temp dir. test/bench/README.md, section
# "etcd peer (replicated log)", has the numbers. Needs: etcd, etcdctl (Debian etcd-server and
# etcd-client), python3, timeout (coreutils); ss (iproute2) for the loopback check.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
prog="$(basename "$0")"
readonly here prog

usage() {
    cat <<EOF
Usage: $prog [--seconds N] [--clients N[,N...]] [--rate N] [--value-bytes N] [--json]
             [--keep-dir DIR] [--target leader|all] [--check-perf s|m|l|xl|off]

Starts three etcd members on 127.0.0.1 (free ports, own data dirs, a unique cluster token),
waits (at most 30 s) until 'etcdctl endpoint health' reports all three healthy, then:

  1. etcd_load.py: N client threads, each on one keep-alive HTTP connection to etcd's v3 JSON
     gateway (POST /v3/kv/put), each sending its next put once the previous one is answered
     (etcd answers once the entry is committed, in the fsynced WAL of 2 of the 3 members, and
     applied; latency includes the gateway's HTTP -> gRPC hop inside etcd). 1 s of
     warm-up, then --seconds measured. Per-request latency p50/p90/p99/max (nearest rank, ms)
     and puts/s. One row per value of --clients (a comma list runs them one after another on
     the same cluster).
  2. etcdctl check perf --load=L: etcd's own check. It always runs 60 s, at a FIXED rate
     (s 150, m 1000, l 8000, xl 15000 puts/s; 50/200/500/1000 clients; 256-byte keys, 1 KiB
     values, over gRPC to all three members) and prints the throughput it reached, its slowest
     request and the standard deviation, each PASS or FAIL. Its throughput is the offered rate
     when the cluster keeps up, so it is a capacity probe, not a maximum.

Options:
  --seconds N       measured seconds per client count (default 10; plus 1 s warm-up)
  --clients N[,N]   concurrent clients (default 1); a comma list gives one row each
  --rate N          target puts/s in all, split over the clients; 0 = as fast as they go (default)
  --value-bytes N   value size of etcd_load.py's puts (default 256; keys about 30 bytes)
  --target T        leader: all clients talk to the leader (default; the log's own commit
                    latency); all: round-robin over the members (followers forward to the leader)
  --check-perf L    etcdctl check perf load: s (default), m, l, xl, or off to skip its 60 s
  --json            also print one JSON line per client count after the table:
                    {"peer":"etcd 3.4.x (3 members, loopback)","puts_per_s":..,"p50_ms":..,
                     "p99_ms":..,"max_ms":..,"clients":..,"seconds":..,"check_perf":"..", ...}
  --keep-dir DIR    put the members' data dirs and logs in DIR (must not exist or be empty) and
                    keep it; without it a temp dir is used and removed on exit
  -h, --help        this text

Table: puts and puts/s over the measured seconds; min/s, max/s: the fewest and most puts answered
in one whole second; latency percentiles in ms; errors (any error fails the run); etcd CPU s: user
+ system CPU of the three members together, load CPU s: of etcd_load.py, both over the whole
etcd_load.py run (its start, the warm-up and the measured seconds). The load average at the start
and end is printed under it (the members, the load and anything else share this machine's cores).

Progress goes to stderr; the table and the JSON lines to stdout. The members are stopped (TERM,
then KILL after 2 s) and the temp dir removed on every exit, also on error and Ctrl-C. Every wait
is bounded (the load by --seconds + 1 + 35 s, check perf by 150 s).
Exit status: 0 on success, 1 when the cluster did not start or a measurement failed, 2 for bad
arguments. A check perf FAIL is reported in the table, not turned into an error.
EOF
}

die() { echo "$prog: $*" >&2; exit 1; }
bad_usage() { echo "$prog: $*" >&2; echo "Try '$prog --help'." >&2; exit 2; }

seconds=10
clients_list=1
rate=0
value_bytes=256
target=leader
check_perf=s
json=0
keep_dir=""

while (($#)); do
    case "$1" in
        --seconds) seconds="${2-}"; shift 2 || bad_usage "--seconds needs a value" ;;
        --clients) clients_list="${2-}"; shift 2 || bad_usage "--clients needs a value" ;;
        --rate) rate="${2-}"; shift 2 || bad_usage "--rate needs a value" ;;
        --value-bytes) value_bytes="${2-}"; shift 2 || bad_usage "--value-bytes needs a value" ;;
        --target) target="${2-}"; shift 2 || bad_usage "--target needs a value" ;;
        --check-perf) check_perf="${2-}"; shift 2 || bad_usage "--check-perf needs a value" ;;
        --keep-dir) keep_dir="${2-}"; shift 2 || bad_usage "--keep-dir needs a value" ;;
        --json) json=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) bad_usage "unknown argument '$1'" ;;
    esac
done

is_uint() { [[ "$1" =~ ^(0|[1-9][0-9]{0,8})$ ]]; } # no leading 0: bash reads 010 as octal
is_uint "$seconds" && ((seconds >= 1 && seconds <= 3600)) || bad_usage "--seconds must be 1..3600"
is_uint "$rate" || bad_usage "--rate must be a whole number 0..999999999"
is_uint "$value_bytes" && ((value_bytes <= 1048576)) || bad_usage "--value-bytes must be 0..1048576"
[[ "$target" == leader || "$target" == all ]] || bad_usage "--target must be leader or all"
[[ "$check_perf" =~ ^(s|m|l|xl|off)$ ]] || bad_usage "--check-perf must be s, m, l, xl or off"
IFS=, read -r -a clients_arr <<<"$clients_list"
((${#clients_arr[@]} >= 1)) || bad_usage "--clients is empty"
for c in "${clients_arr[@]}"; do
    is_uint "$c" && ((c >= 1 && c <= 1024)) || bad_usage "--clients values must be 1..1024"
done

for tool in etcd etcdctl python3 timeout; do
    command -v "$tool" >/dev/null || die "'$tool' not found (apt-get install -y etcd-server etcd-client)"
done
[[ -r "$here/etcd_load.py" ]] || die "$here/etcd_load.py not found"

# Nothing from the caller's environment steers etcd or etcdctl (both read ETCD_* / ETCDCTL_*),
# and no proxy sits between the clients and 127.0.0.1.
while read -r var; do unset "$var"; done < <(compgen -e | grep -E '^(ETCD_|ETCDCTL_)' || true)
unset http_proxy https_proxy HTTP_PROXY HTTPS_PROXY all_proxy ALL_PROXY grpc_proxy GRPC_PROXY
export NO_PROXY=127.0.0.1 no_proxy=127.0.0.1
export ETCDCTL_API=3

etcd_version="$(etcd --version 2>/dev/null | awk '/^etcd Version:/ {print $3}')"
[[ -n "$etcd_version" ]] || die "cannot read 'etcd --version'"
peer_name="etcd ${etcd_version} (3 members, loopback)"

# --- work dir and cleanup ---------------------------------------------------------------------
pids=()
watchdog=""
work=""
remove_work=0
cleanup() {
    local rc=$?
    trap - EXIT INT TERM HUP
    local pid alive=()
    [[ -n "$watchdog" ]] && kill -KILL "$watchdog" 2>/dev/null || true
    for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null && alive+=("$pid"); done
    # A leader that is TERMed tries to hand its leadership to a member that is stopping too and
    # waits for that (seconds); the data is disposable (and etcd's WAL is crash-safe), so 2 s.
    local deadline=$((SECONDS + 2))
    for pid in "${alive[@]}"; do
        while kill -0 "$pid" 2>/dev/null && ((SECONDS < deadline)); do sleep 0.1; done
        kill -KILL "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
    done
    if ((remove_work)) && [[ -n "$work" && -d "$work" ]]; then rm -rf -- "$work"; fi
    if [[ -n "$keep_dir" && -d "$keep_dir" ]]; then echo "$prog: kept $keep_dir" >&2; fi
    exit "$rc"
}
trap cleanup EXIT
trap 'echo "$prog: interrupted" >&2; exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

if [[ -n "$keep_dir" ]]; then
    if [[ -e "$keep_dir" ]]; then
        [[ -d "$keep_dir" && -z "$(ls -A "$keep_dir")" ]] || die "--keep-dir $keep_dir exists and is not an empty directory"
    fi
    mkdir -p "$keep_dir"
    work="$(cd "$keep_dir" && pwd)"
else
    work="$(mktemp -d "${TMPDIR:-/tmp}/etcd_peer.XXXXXX")"
    remove_work=1
fi

show_logs() {
    local i
    for i in 0 1 2; do
        [[ -f "$work/m$i.log" ]] || continue
        echo "---- member m$i: last 20 lines of $work/m$i.log" >&2
        tail -n 20 "$work/m$i.log" >&2 || true
    done
}

# --- ports, members ---------------------------------------------------------------------------
# Six distinct free ports on 127.0.0.1: bound at once (so they differ), then released for etcd.
read -r -a ports < <(python3 -c '
import socket
socks = []
for _ in range(6):
    s = socket.socket(); s.bind(("127.0.0.1", 0)); socks.append(s)
print(" ".join(str(s.getsockname()[1]) for s in socks))
for s in socks: s.close()')
((${#ports[@]} == 6)) || die "could not pick six free loopback ports"

peer_url() { echo "http://127.0.0.1:${ports[$1]}"; }
client_url() { echo "http://127.0.0.1:${ports[$(($1 + 3))]}"; }
initial_cluster="m0=$(peer_url 0),m1=$(peer_url 1),m2=$(peer_url 2)"
endpoints="$(client_url 0),$(client_url 1),$(client_url 2)"
token="cadre-etcd-peer-$$-$(date +%s%N)-$RANDOM"

load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "$prog: $peer_name, clients $endpoints, work dir $work, load average $load_start" >&2
for i in 0 1 2; do
    # setsid: a Ctrl-C at the terminal reaches this script and its load, not the members (they
    # would shut down under the running load); cleanup() stops them.
    setsid etcd --name "m$i" --data-dir "$work/m$i.data" \
        --listen-peer-urls "$(peer_url "$i")" --initial-advertise-peer-urls "$(peer_url "$i")" \
        --listen-client-urls "$(client_url "$i")" --advertise-client-urls "$(client_url "$i")" \
        --initial-cluster "$initial_cluster" --initial-cluster-state new \
        --initial-cluster-token "$token" --logger zap --log-outputs stderr \
        >"$work/m$i.log" 2>&1 </dev/null &
    pids+=($!)
done

# If this script dies without running cleanup() (SIGKILL), the watchdog stops the members within
# about 1 s. As an asynchronous command of a non-interactive shell it ignores Ctrl-C.
(
    trap '' TERM
    while kill -0 "$$" 2>/dev/null; do sleep 1; done
    kill -KILL "${pids[@]}" 2>/dev/null || true
    if ((remove_work)); then sleep 0.5; rm -rf -- "$work"; fi
) </dev/null >/dev/null 2>&1 &
watchdog=$!
disown "$watchdog" # no "Killed" job notice when cleanup() ends it

ctl() { timeout --foreground -k 5 10 etcdctl --endpoints="$endpoints" --dial-timeout=2s --command-timeout=5s "$@"; }

healthy=0
health_out=""
deadline=$((SECONDS + 30))
while ((SECONDS < deadline)); do
    for i in 0 1 2; do
        kill -0 "${pids[$i]}" 2>/dev/null || { show_logs; die "member m$i exited during start-up"; }
    done
    health_out="$(ctl endpoint health 2>&1 || true)"
    if (($(grep -c 'is healthy' <<<"$health_out" || true) == 3)); then healthy=1; break; fi
    sleep 0.3
done
if ((!healthy)); then
    echo "$prog: last 'etcdctl endpoint health':" >&2
    echo "$health_out" >&2
    show_logs
    die "the three members were not all healthy within 30 s"
fi
echo "$prog: all three members healthy" >&2

# CPU seconds (utime + stime) of every member, summed.
clk_tck="$(getconf CLK_TCK)"
members_cpu_ticks() {
    local pid sum=0 stat
    for pid in "${pids[@]}"; do
        stat="$(cat "/proc/$pid/stat" 2>/dev/null)" || continue
        stat="${stat##*) }" # fields after "(comm) ": state is field 3, utime 14, stime 15
        read -r -a f <<<"$stat"
        sum=$((sum + f[11] + f[12]))
    done
    echo "$sum"
}

# --- etcd_load.py, one row per client count ---------------------------------------------------
results=()
for c in "${clients_arr[@]}"; do
    echo "$prog: etcd_load.py: $c client(s) -> $target, ${seconds} s after 1 s warm-up" >&2
    cpu0="$(members_cpu_ticks)"
    if ! out="$(timeout --foreground -k 5 $((seconds + 1 + 35)) python3 "$here/etcd_load.py" --endpoints "$endpoints" \
        --target "$target" --clients "$c" --seconds "$seconds" --warmup-s 1 --rate "$rate" \
        --value-bytes "$value_bytes" --key-prefix "/cadre-etcd-load/c$c/" --json)"; then
        echo "$out" >&2
        show_logs
        die "etcd_load.py failed with $c client(s)"
    fi
    cpu1="$(members_cpu_ticks)"
    results+=("$(python3 -c 'import json,sys; r=json.loads(sys.argv[1]); r["etcd_cpu_s"]=round(int(sys.argv[2])/int(sys.argv[3]),2); print(json.dumps(r))' \
        "$out" "$((cpu1 - cpu0))" "$clk_tck")")
done

# --- etcdctl check perf -----------------------------------------------------------------------
check_summary="off"
if [[ "$check_perf" != off ]]; then
    echo "$prog: etcdctl check perf --load=$check_perf (60 s)" >&2
    check_rc=0
    cpu0="$(members_cpu_ticks)"
    check_out="$(timeout --foreground -k 5 150 etcdctl --endpoints="$endpoints" --dial-timeout=2s \
        check perf --load="$check_perf" 2>&1)" || check_rc=$?
    check_summary="$(tr '\r' '\n' <<<"$check_out" | grep -E '^(PASS|FAIL|Slowest|Stddev)' | paste -sd ';' - | sed 's/;/; /g')"
    if [[ -z "$check_summary" ]]; then
        echo "$check_out" | tail -n 20 >&2
        die "etcdctl check perf printed no result (exit $check_rc)"
    fi
    cpu1="$(members_cpu_ticks)"
    check_summary="load=$check_perf: $check_summary; etcd CPU $(((cpu1 - cpu0) / clk_tck)) s"
fi

# --- loopback check: every socket the members have open now is on 127.0.0.1 --------------------
loopback="not checked (no ss)"
if command -v ss >/dev/null; then
    socks="$(ss -Htanp 2>/dev/null | grep -E "pid=($(IFS='|'; echo "${pids[*]}"))," || true)"
    if [[ -z "$socks" ]]; then
        loopback="not checked (ss shows no process info)"
    elif awk '{print $4; if ($1 != "LISTEN") print $5}' <<<"$socks" | grep -vqE '^127\.0\.0\.1:[0-9]+$'; then
        echo "$socks" >&2
        die "a member has a socket that is not on 127.0.0.1 (above)"
    else
        loopback="yes (the members' $(wc -l <<<"$socks") open sockets at the end, all 127.0.0.1)"
    fi
fi

# --- report -----------------------------------------------------------------------------------
load_end="$(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$peer_name" "$check_summary" "$loopback" "$json" "$load_start" "$load_end" "${results[@]}" <<'EOF'
import json, sys
peer, check, loopback, want_json = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4] == "1"
load_start, load_end = sys.argv[5], sys.argv[6]
rows = [json.loads(a) for a in sys.argv[7:]]
cols = [("clients", "clients"), ("target", "target"), ("rate", "rate"), ("seconds", "s"),
        ("puts", "puts"), ("puts_per_s", "puts/s"), ("per_second_min", "min/s"),
        ("per_second_max", "max/s"), ("p50_ms", "p50 ms"), ("p90_ms", "p90 ms"),
        ("p99_ms", "p99 ms"), ("max_ms", "max ms"), ("errors", "errors"),
        ("etcd_cpu_s", "etcd CPU s"), ("load_cpu_s", "load CPU s")]
def cell(r, k):
    v = r.get(k)
    if k == "rate":
        return "max" if not v else f"{v:g}"
    return "-" if v is None else f"{v:g}" if isinstance(v, float) else str(v)
table = [[h for _, h in cols]] + [[cell(r, k) for k, _ in cols] for r in rows]
widths = [max(len(row[i]) for row in table) for i in range(len(cols))]
print(f"{peer}; value {rows[0]['value_bytes']} bytes; loopback only: {loopback}")
for n, row in enumerate(table):
    print("  ".join(c.rjust(w) for c, w in zip(row, widths)))
    if n == 0:
        print("  ".join("-" * w for w in widths))
print(f"etcdctl check perf: {check}")
print(f"load average (1/5/15 min): {load_start} at the start, {load_end} at the end; "
      f"{len(rows)} row(s) after 1 s warm-up each")
if want_json:
    for r in rows:
        out = {"peer": peer, "puts_per_s": r["puts_per_s"], "p50_ms": r["p50_ms"],
               "p99_ms": r["p99_ms"], "max_ms": r["max_ms"], "clients": r["clients"],
               "seconds": r["seconds"], "check_perf": check, "p90_ms": r["p90_ms"],
               "puts": r["puts"], "target": r["target"], "rate": r["rate"],
               "value_bytes": r["value_bytes"], "errors": r["errors"],
               "etcd_cpu_s": r["etcd_cpu_s"], "load_cpu_s": r["load_cpu_s"],
               "loadavg_start": load_start, "loadavg_end": load_end}
        print(json.dumps(out))
EOF
