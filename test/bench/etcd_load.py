#!/usr/bin/env python3
"""etcd_load.py: per-request write latency of an etcd 3.4 cluster, over its v3 HTTP/JSON gateway.

The load half of test/bench/etcd_peer.sh (test/bench/README.md, "etcd peer (replicated log)").
Python 3 standard library only. N client threads each keep one HTTP/1.1 keep-alive connection
(http.client) and send sequential puts (POST /v3/kv/put, base64 key and value): a client sends its
next put only once the previous one has been answered, and etcd answers a put only once its log
entry is committed by Raft (a majority, 2 of 3 members, has it in its WAL; etcd fsyncs the WAL)
and applied on the member that took the request. So each latency is one commit through the
replicated log as a client sees it, plus the gateway's HTTP -> gRPC hop inside etcd.

    etcd_load.py --endpoints http://127.0.0.1:23790,http://127.0.0.1:23791 --clients 4 --seconds 10
    etcd_load.py --endpoints ... --clients 16 --rate 2000 --value-bytes 256 --json

--target leader (default): every client talks to the leader (found with /v3/maintenance/status);
--target all: clients are spread round-robin over the endpoints (followers forward to the leader).
--rate R: R puts/s in all, split evenly over the clients; a client waits for its next slot and one
that falls behind does not catch up (its later slots move), so the achieved rate shows whether the
cluster kept up; latency is always from sending the request to reading the whole response.
The first --warmup-s seconds are sent but not counted. Stops after --seconds (plus warm-up) or once
--count puts were counted, whichever comes first; each request has a --timeout-s socket timeout,
so the run is bounded in time.

Output: a plain report (or, with --json, one JSON line): puts, puts/s, p50/p90/p99/max latency in
ms (nearest-rank percentiles), per-second minimum and maximum, errors, this process's CPU seconds.
Exit status: 0 when the run completed without an error, 1 when any put failed (the report is
still printed), 2 for bad arguments or an unreachable cluster.
"""

import argparse
import base64
import http.client
import json
import math
import os
import signal
import sys
import threading
import time
import urllib.parse

PUT_PATH = "/v3/kv/put"  # etcd 3.4 serves both /v3/ and /v3beta/; 3.5 dropped /v3beta/
STATUS_PATH = "/v3/maintenance/status"


def parse_endpoint(url):
    parsed = urllib.parse.urlparse(url)
    if parsed.scheme != "http" or not parsed.hostname or not parsed.port:
        raise ValueError(f"endpoint {url!r}: expected http://HOST:PORT")
    return parsed.hostname, parsed.port


def post_json(conn, path, obj):
    body = json.dumps(obj).encode()
    conn.request("POST", path, body=body, headers={"Content-Type": "application/json"})
    resp = conn.getresponse()
    data = resp.read()  # read it all, or the keep-alive connection cannot be reused
    if resp.status != 200:
        raise RuntimeError(f"HTTP {resp.status}: {data[:200].decode(errors='replace')}")
    return json.loads(data)


def find_leader(endpoints, timeout_s):
    """Returns the index of the endpoint whose member id is the leader's, or raises."""
    leaders, members = set(), {}
    for i, (host, port) in enumerate(endpoints):
        conn = http.client.HTTPConnection(host, port, timeout=timeout_s)
        try:
            status = post_json(conn, STATUS_PATH, {})
        finally:
            conn.close()
        # uint64 fields are JSON strings in the gateway's encoding
        members[str(status["header"]["member_id"])] = i
        leaders.add(str(status.get("leader", "0")))
    if len(leaders) != 1:
        raise RuntimeError(f"the endpoints disagree about the leader: {sorted(leaders)}")
    leader = leaders.pop()
    if leader not in members:
        raise RuntimeError(f"leader {leader} is none of the given endpoints")
    return members[leader]


def nearest_rank(sorted_values, p):
    if not sorted_values:
        return float("nan")
    rank = max(1, math.ceil(p / 100.0 * len(sorted_values)))
    return sorted_values[rank - 1]


class Shared:
    def __init__(self, count_limit):
        self.lock = threading.Lock()
        self.counted = 0
        self.count_limit = count_limit  # 0: no limit
        self.stop = threading.Event()
        self.errors = []  # (client, message)

    def take_slot(self):
        """True when this put may be counted (the --count budget is not spent)."""
        with self.lock:
            if self.count_limit and self.counted >= self.count_limit:
                self.stop.set()
                return False
            self.counted += 1
            return True


def client_loop(index, endpoint, args, t_start, t_measure, t_end, shared, out):
    host, port = endpoint
    value_b64 = base64.b64encode(b"v" * args.value_bytes).decode()
    key_prefix = f"{args.key_prefix}c{index:04d}/"
    interval = args.clients / args.rate if args.rate > 0 else 0.0
    # stagger the clients' slots over one interval so a paced load is smooth, not in bursts
    next_send = t_start + (index * interval / args.clients if interval else 0.0)
    latencies = []  # (send time, seconds), counted puts only
    conn = http.client.HTTPConnection(host, port, timeout=args.timeout_s)
    seq = 0
    try:
        while not shared.stop.is_set():
            now = time.perf_counter()
            if interval:
                if next_send > now:
                    if next_send >= t_end:
                        break
                    time.sleep(next_send - now)
                    now = time.perf_counter()
                next_send = max(next_send + interval, now)  # behind: no catch-up burst
            if now >= t_end:
                break
            counted = now >= t_measure
            if counted and not shared.take_slot():
                break
            key = base64.b64encode(f"{key_prefix}{seq % args.keys_per_client}".encode()).decode()
            seq += 1
            sent = time.perf_counter()
            try:
                reply = post_json(conn, PUT_PATH, {"key": key, "value": value_b64})
                if "header" not in reply:
                    raise RuntimeError(f"reply without header: {str(reply)[:200]}")
            except (OSError, http.client.HTTPException, RuntimeError, ValueError) as exc:
                with shared.lock:
                    shared.errors.append((index, f"{type(exc).__name__}: {exc}"))
                    too_many = len(shared.errors) >= args.max_errors
                if too_many:
                    shared.stop.set()
                    break
                conn.close()
                time.sleep(0.05)  # a refused connection would fail again at once
                conn = http.client.HTTPConnection(host, port, timeout=args.timeout_s)
                continue
            if counted:
                latencies.append((sent, time.perf_counter() - sent))
    finally:
        conn.close()
        out[index] = latencies


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--endpoints", required=True,
                    help="comma-separated client URLs, http://HOST:PORT")
    ap.add_argument("--target", choices=("leader", "all"), default="leader",
                    help="leader: every client talks to the leader (default); all: round-robin")
    ap.add_argument("--clients", type=int, default=1, help="concurrent clients (threads), default 1")
    ap.add_argument("--seconds", type=float, default=10.0, help="measured seconds, default 10")
    ap.add_argument("--warmup-s", type=float, default=1.0,
                    help="seconds of load before measuring, default 1")
    ap.add_argument("--count", type=int, default=0,
                    help="stop after this many counted puts in all (0: no limit, the default)")
    ap.add_argument("--rate", type=float, default=0.0,
                    help="target puts/s in all, 0 = as fast as the clients go (default)")
    ap.add_argument("--value-bytes", type=int, default=256, help="value size, default 256")
    ap.add_argument("--keys-per-client", type=int, default=1000,
                    help="each client cycles over this many keys, default 1000")
    ap.add_argument("--key-prefix", default="/cadre-etcd-load/", help="key prefix")
    ap.add_argument("--timeout-s", type=float, default=5.0, help="socket timeout per request")
    ap.add_argument("--max-errors", type=int, default=20, help="stop after this many failed puts")
    ap.add_argument("--json", action="store_true", help="print one JSON line instead of a report")
    args = ap.parse_args()
    # Ctrl-C ends the run at once and quietly; etcd_peer.sh reports the interruption.
    signal.signal(signal.SIGINT, signal.SIG_DFL)

    def bad(msg):
        print(f"etcd_load.py: {msg}", file=sys.stderr)
        sys.exit(2)

    if args.clients < 1 or args.clients > 1024:
        bad("--clients must be 1..1024")
    if not (0 < args.seconds <= 3600) or not (0 <= args.warmup_s <= 600):
        bad("--seconds must be in (0, 3600] and --warmup-s in [0, 600]")
    if args.rate < 0 or args.count < 0 or args.value_bytes < 0 or args.keys_per_client < 1:
        bad("--rate, --count and --value-bytes must be >= 0, --keys-per-client >= 1")
    try:
        endpoints = [parse_endpoint(u.strip()) for u in args.endpoints.split(",") if u.strip()]
    except ValueError as exc:
        bad(str(exc))
    if not endpoints:
        bad("--endpoints is empty")

    try:
        leader = find_leader(endpoints, args.timeout_s)
    except (OSError, http.client.HTTPException, RuntimeError, ValueError, KeyError) as exc:
        bad(f"cannot read the cluster's status: {type(exc).__name__}: {exc}")
    if args.target == "leader":
        assigned = [endpoints[leader]] * args.clients
    else:
        assigned = [endpoints[i % len(endpoints)] for i in range(args.clients)]

    shared = Shared(args.count)
    out = [None] * args.clients
    cpu0 = os.times()
    t_start = time.perf_counter() + 0.05
    t_measure = t_start + args.warmup_s
    t_end = t_measure + args.seconds
    threads = [threading.Thread(target=client_loop, daemon=True,
                                args=(i, assigned[i], args, t_start, t_measure, t_end, shared, out))
               for i in range(args.clients)]
    for t in threads:
        t.start()
    # every request is bounded by its socket timeout; allow a few of them past the end
    join_deadline = t_end + 3 * args.timeout_s + 2
    for t in threads:
        t.join(max(0.0, join_deadline - time.perf_counter()))
    stuck = sum(1 for t in threads if t.is_alive())
    t_done = time.perf_counter()
    cpu1 = os.times()

    samples = [s for lst in out if lst for s in lst]
    lat = sorted(s[1] for s in samples)
    if samples:
        if shared.errors:  # stopped early by errors: up to then
            measured_s = min(t_done, t_end) - t_measure
        elif args.count and shared.stop.is_set():  # stopped on --count: to the last reply
            measured_s = max(s[0] + s[1] for s in samples) - t_measure
        else:  # the whole window (paced clients may stop before its end: no slot was left)
            measured_s = t_end - t_measure
        buckets = {}
        for sent, dur in samples:
            sec = int(sent + dur - t_measure)
            if 0 <= sec < int(measured_s):  # whole seconds only
                buckets[sec] = buckets.get(sec, 0) + 1
        per_sec = [buckets.get(i, 0) for i in range(int(measured_s))]
    else:
        measured_s, per_sec = 0.0, []
    puts = len(lat)
    result = {
        "puts": puts,
        "seconds": round(measured_s, 3),
        "puts_per_s": round(puts / measured_s, 1) if measured_s > 0 else 0.0,
        "p50_ms": round(nearest_rank(lat, 50) * 1e3, 3) if lat else None,
        "p90_ms": round(nearest_rank(lat, 90) * 1e3, 3) if lat else None,
        "p99_ms": round(nearest_rank(lat, 99) * 1e3, 3) if lat else None,
        "max_ms": round(lat[-1] * 1e3, 3) if lat else None,
        "per_second_min": min(per_sec) if per_sec else None,
        "per_second_max": max(per_sec) if per_sec else None,
        "clients": args.clients,
        "target": args.target,
        "rate": args.rate,
        "value_bytes": args.value_bytes,
        "errors": len(shared.errors),
        "stuck_clients": stuck,
        "load_cpu_s": round((cpu1.user - cpu0.user) + (cpu1.system - cpu0.system), 2),
    }
    if args.json:
        print(json.dumps(result), flush=True)
    else:
        print(f"puts {puts} in {result['seconds']} s = {result['puts_per_s']} puts/s "
              f"(per whole second {result['per_second_min'] if per_sec else '-'}.."
              f"{result['per_second_max'] if per_sec else '-'}), "
              f"{args.clients} client(s) -> {args.target}")
        print(f"latency ms: p50 {result['p50_ms']}  p90 {result['p90_ms']}  "
              f"p99 {result['p99_ms']}  max {result['max_ms']}")
        print(f"errors {len(shared.errors)}, load generator CPU {result['load_cpu_s']} s")
    for client, msg in shared.errors[:5]:
        print(f"etcd_load.py: client {client}: {msg}", file=sys.stderr)
    if stuck:
        print(f"etcd_load.py: {stuck} client(s) still waiting at the end", file=sys.stderr)
    sys.exit(1 if shared.errors or stuck or puts == 0 else 0)


if __name__ == "__main__":
    main()
