#!/usr/bin/env bash
# reorgd_soak.sh: a long soak of cadre-reorgd on Raft with leader kills. Three replicas on
# loopback (each with its own journal in a temp dir), reorgd_load --mode rate --kind cycle at a
# fixed rate (patrol events and the achieved reports of the goals they make, so goals come and
# go), the leader killed with SIGKILL every --kill-every-s and started again 1 s later on its
# journal (as systemd's Restart= would), and every replica's RSS and journal size (db + wal)
# sampled into a CSV. At the end a summary: events acknowledged, kills, losses, RSS and journal
# at minute --warm-min and at the end, PASS/FAIL. Not run in CI (test/bench/README.md, "Soak").
# Needs: a build tree with cadre-reorgd and reorgd_load; sqlite3 (optional: per-table sizes).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
prog="$(basename "$0")"
readonly here repo prog

usage() {
    cat <<EOF
Usage: $prog [--minutes N] [--rate R] [--kill-every-s S] [--sample-every-s S] [--domain D]
             [--out DIR] [--build DIR] [--reorgd PATH] [--load PATH] [--warm-min N]
             [--flat-pct P] [--flat-mb M]
       $prog --summarize DIR

Starts cadre-reorgd r1, r2, r3 (--replicas r1,r2,r3, ied organization, one journal each in a
temp dir, CYCLONEDDS_URI=file://$repo/config/cyclonedds/loopback.xml: nothing leaves lo),
waits (at most 30 s) for a leader, then runs for --minutes:

  - reorgd_load --mode rate --kind cycle --rate R --seconds (60 x minutes) --warmup-s 1: about
    R inputs/s in all (R/2 patrol events, each making a PatrolArea goal, and R/2 achieved
    reports for them, sent as soon as a patroller is assigned one); it checks that no sender's
    acknowledged watermark ever goes back, from any term (lost_total in its result line; a
    regression is a FAIL; lost_overtaken says how many a later higher ack overtook).
  - every --kill-every-s (not at t = 0, not at the end): the current leader, found from the
    replicas' logs (the highest term in a "replica rN is leader in term T" line, not followed
    by "is no longer leader of term T"), gets SIGKILL; 1 s later it is started again with
    the same command line on its journal. The time until a replica logs a higher term as
    leader is recorded. A replica that exits by itself is also restarted 1 s later (counted
    as an unexpected exit, a FAIL).
  - every --sample-every-s (t = 0 first): one CSV row per replica (and one for the load
    generator): VmRSS, journal size (rN.db + rN.db-wal), the leader's term.

t is seconds since the load generator was started. The programs are copied into the temp dir
first, so a rebuild during the run cannot change the binary a restart executes.

Options:
  --minutes N         length of the run (default 30)
  --rate R            inputs/s offered in all (default 1000)
  --kill-every-s S    leader kill period (default 120; 0: never kill)
  --sample-every-s S  sample period (default 30)
  --domain D          DDS domain id, 0..232 (default 231: the tests use 1..230)
  --out DIR           results dir (created; must be empty if it exists); default a new dir
                      ${TMPDIR:-/tmp}/reorgd-soak.XXXXXX. It is kept; the journals are not.
  --build DIR         build tree (default $repo/build)
  --reorgd PATH       cadre-reorgd (default DIR/services/reorg/app/cadre-reorgd)
  --load PATH         reorgd_load (default DIR/test/bench/reorgd_load)
  --warm-min N        flatness is judged from this minute on (default 5)
  --flat-pct P, --flat-mb M
                      "flat" (defaults 10 and 8): nothing grows by more than max(P % of the
                      earlier value, M MiB) from minute N = --warm-min on, judged on
                      (P) the largest journal size of each replica in the first N minutes
                      after minute N vs in the last N minutes,
                      (R) the largest RSS of the replicas in each role (leader, follower: a
                      leader holds its writers' history, about 10 MiB more) in those two
                      windows, each process from 2 minutes after its start (a restarted
                      replica catches up first), and
                      (L) the RSS of each replica process in each role it held for N minutes
                      or more from 2 minutes in: its first vs its last sample in that role.
                      Each replica's largest RSS in the two windows is printed, not judged
                      (it mixes roles). The samples at minute N and at the
                      end are printed (RSS, journal, growth) but not judged on their own:
                      a replica that a kill restarted just before one of them starts low
                      and climbs back, so they compare processes of different ages.
                      The journal is also shown without the goal_archive table's pages
                      (sqlite3 dbstat at minute N and at the end, read-only on the live
                      journals), not judged: the archive keeps every final goal by design.
  --summarize DIR     print (and rewrite DIR/summary.txt from) a finished run's files
  -h, --help          this text

In DIR: samples.csv (t_s,replica,pid,rss_kb,journal_bytes,term,role,load1,wal_bytes: journal
bytes = rN.db + rN.db-wal, wal_bytes the -wal alone; role is leader, follower, down or load;
term the leader's term in the logs at that moment; load1 the 1-minute load average), kills.csv
(t_s,killed,pid,term,new_leader,new_term,elected_ms), events.log (the timeline), r1.log r2.log
r3.log (each replica's output, appended over restarts), load.log, journal_tables.txt (bytes per
SQLite table at minute --warm-min, at the end and after the replicas stopped, if sqlite3 is
installed), archive.txt (goal_archive bytes and db + wal bytes at minute N and at the end),
params.sh (what --summarize reads) and summary.txt (also printed on stdout).

Progress goes to stderr. Every process is stopped (TERM, then KILL after 5 s) and the temp dir
removed on every exit, also on error and Ctrl-C; a watchdog does it if this script is killed.
Every wait is bounded.
Exit status: 0 PASS, 1 FAIL or an error, 2 bad arguments.
EOF
}

die() { echo "$prog: $*" >&2; exit 1; }
bad_usage() { echo "$prog: $*" >&2; echo "Try '$prog --help'." >&2; exit 2; }

# --- summary (also: --summarize DIR) ----------------------------------------------------------
# Reads DIR's params.sh, samples.csv, kills.csv, load.log, r*.log, archive.txt and
# journal_tables.txt; prints the summary (and writes DIR/summary.txt); fails unless PASS.
summarize() {
    local dir=$1 minutes rate kill_every_s sample_every_s domain warm_min flat_pct flat_mb
    local load_start load_end load_rc kills unexpected have_sqlite cores
    # shellcheck source=/dev/null
    source "$dir/params.sh"
    local warm_s=$((warm_min * 60)) total_s=$((minutes * 60)) win=$((warm_min * 60))
    local result lost_lines lost_total lost_overtaken terms stepdowns flat=1 ok=1 reasons=()
    result="$(grep -m1 '^result ' "$dir/load.log" || true)"
    field() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<"$result"; }
    lost_lines="$(grep -c '^lost ' "$dir/load.log" || true)"
    lost_total="$(field lost_total)"
    lost_overtaken="$(field lost_overtaken)"
    {
    echo "reorgd_soak (summary written $(date -u +%Y-%m-%dT%H:%M:%SZ)): $minutes min, offered $rate inputs/s (cycle), kill every ${kill_every_s}s, sample every ${sample_every_s}s, domain $domain"
    echo "host: $cores cores; load average at start $load_start, at end $load_end"
    echo "load generator: exit code $load_rc"
    echo "  ${result:-no result line}"
    grep -m1 '^latency ' "$dir/load.log" | sed 's/^/  /' || true
    grep -m1 '^refused ' "$dir/load.log" | sed 's/^/  /' || true
    awk '/^second [0-9]+ acked/ { n++; a = $4 + 0; s += a; if (a == 0) { z++; run++; if (run > mz) mz = run } else run = 0;
                                  if (n == 1 || a < mn) mn = a; if (a > mx) mx = a }
         END { if (n) printf "  per second: %d seconds, mean %.0f, min %d, max %d; %d seconds with 0 acked (longest run %d)\n", n, s / n, mn, mx, z, mz }' \
        "$dir/load.log"
    if [[ -n "$lost_total" ]]; then
        echo "  acknowledged watermark regressions: lost_total=$lost_total ($lost_lines 'lost' lines);" \
            "overtaken later by a higher ack (a stale ack: the state had the inputs): ${lost_overtaken:-?};" \
            "never overtaken (inputs gone): $((lost_total - ${lost_overtaken:-0}))"
    else
        echo "  acknowledged watermark regressions: not reported by this reorgd_load (no lost_total)"
    fi
    grep '^lost ' "$dir/load.log" | head -n 20 | sed 's/^/    /' || true
    echo "leader kills: $kills; unexpected replica exits: $unexpected"
    terms="$(cat "$dir"/r[123].log | grep -c 'is leader in term' || true)"
    stepdowns="$(cat "$dir"/r[123].log | grep -c 'is no longer leader of term' || true)"
    echo "  leaders elected: $terms (1 at the start, $kills after kills, $((terms - 1 - kills)) after a leader stepped down by itself); step-downs logged: $stepdowns"
    awk -F, 'NR > 1 && $7 != "" { x = $7 + 0; for (i = ++n; i > 1 && v[i - 1] > x; i--) v[i] = v[i - 1]; v[i] = x }
             NR > 1 && $7 == "" { miss++ }
             END { if (n) { printf "  kill -> next leader logged: min %d ms, median %d ms, max %d ms (%d kills)", v[1], v[int((n + 1) / 2)], v[n], n }
                   if (miss) printf "; %d kills without a new leader", miss; if (n || miss) print "" }' "$dir/kills.csv"
    echo "flat: a growth <= max(${flat_pct} % of the earlier value, ${flat_mb} MiB) from minute $warm_min on. Judged on"
    echo "  (P) each replica's journal: the largest value in the first vs the last $warm_min minutes after minute $warm_min,"
    echo "  (R) RSS per role (a leader holds its writers' history): the largest in those two windows, each process from 2 min in (catch-up),"
    echo "  (L) RSS of each replica process in each role held >= $warm_min min from 2 min in: first vs last sample in that role."
    echo "  Each replica's largest RSS in the two windows is printed (P RSS), not judged: it mixes leader and follower samples."
    echo "  The single samples at minute $warm_min and at the end are printed, not judged: a replica a kill restarted"
    echo "  just before either sample starts low and climbs back, so they compare processes of different ages."
    awk -F, -v warm="$warm_s" -v total="$total_s" -v win="$win" -v pct="$flat_pct" -v mb="$flat_mb" '
        function lim(v) { return (v * pct / 100 > mb * 1048576) ? v * pct / 100 : mb * 1048576 }
        function verdict(a, b) { return (a >= 0 && b >= 0 && b - a <= lim(a)) ? "ok" : "GROWS" }
        NR == 1 || $2 == "load" { next }
        {
            t = $1 + 0; r = $2; p = $3
            rows[r]++
            rss = ($4 != "") ? $4 * 1024 : -1
            j = $5 + 0
            if (!(r in w_t) || (t - warm)^2 < (w_t[r] - warm)^2) { w_t[r] = t; w_rss[r] = rss; w_j[r] = j }
            e_rss[r] = rss; e_j[r] = j
            if (t >= warm && t <= warm + win) { if (rss > a_rss[r]) a_rss[r] = rss; if (j > a_j[r]) a_j[r] = j }
            if (t >= total - win) { if (rss > b_rss[r]) b_rss[r] = rss; if (j > b_j[r]) b_j[r] = j }
            if (t >= warm && prev_pid[r] != "" && p != prev_pid[r]) restarts[r]++
            # per process: RSS changes between its consecutive samples, by role at the later one
            if (rss >= 0 && p != "") {
                k = r " " p
                if (!(k in first_t)) { first_t[k] = t; procs[++np] = k }
                if (t - first_t[k] >= 120 && !(k in base)) { base[k] = rss; base_t[k] = t }
                last[k] = rss; last_t[k] = t
                if (t - first_t[k] >= 120) {
                    role = $7
                    if (t >= warm && t <= warm + win && rss > ra[role]) ra[role] = rss
                    if (t >= total - win && rss > rb[role]) rb[role] = rss
                    kr = k " " role
                    if (!(kr in rbase)) { rbase[kr] = rss; rbase_t[kr] = t; rprocs[++nr] = kr }
                    rlast[kr] = rss; rlast_t[kr] = t
                }
                if ((k in prev_rss) && prev_t[k] - first_t[k] >= 120) { d = rss - prev_rss[k]; dt = t - prev_t[k]
                                     if ($7 == "leader") { lead_d += d; lead_t += dt } else { fol_d += d; fol_t += dt } }
                prev_rss[k] = rss; prev_t[k] = t
            }
            prev_pid[r] = p
        }
        END {
            printf "  %-3s %-28s %-30s %-8s %s\n", "", "RSS MiB t=" warm "s -> end", "journal MiB t=" warm "s -> end", "restarts", "peak RSS (not judged); (P) peak journal, first/last " win "s"
            bad = 0
            for (r in rows) { # insertion sort by name (mawk has no asort)
                for (i = ++n; i > 1 && names[i - 1] > r; i--) names[i] = names[i - 1]
                names[i] = r
            }
            for (i = 1; i <= n; i++) {
                r = names[i]
                prv = verdict(a_rss[r], b_rss[r]); pjv = verdict(a_j[r], b_j[r])
                if (pjv != "ok") bad = 1
                if (prv != "ok") prv = "(mixed roles)"
                printf "  %-3s %6.1f -> %6.1f (%+6.1f)       %7.1f -> %7.1f (%+7.1f)      %-8d %.1f/%.1f %s; %.1f/%.1f %s\n", r,
                    w_rss[r] / 1048576, e_rss[r] / 1048576, (e_rss[r] - w_rss[r]) / 1048576,
                    w_j[r] / 1048576, e_j[r] / 1048576, (e_j[r] - w_j[r]) / 1048576, restarts[r] + 0,
                    a_rss[r] / 1048576, b_rss[r] / 1048576, prv, a_j[r] / 1048576, b_j[r] / 1048576, pjv
            }
            split("leader follower", roles, " ")
            for (i = 1; i <= 2; i++) {
                role = roles[i]
                if (!(role in ra) || !(role in rb)) { printf "  (R) %-8s not in both windows\n", role; continue }
                v = verdict(ra[role], rb[role]); if (v != "ok") bad = 1
                printf "  (R) %-8s peak RSS %.1f MiB in t=%d..%d s -> %.1f MiB in the last %d s (%+.1f) %s\n", role,
                    ra[role] / 1048576, warm, warm + win, rb[role] / 1048576, win, (rb[role] - ra[role]) / 1048576, v
            }
            long = 0
            for (i = 1; i <= nr; i++) {
                kr = rprocs[i]
                if (rlast_t[kr] - rbase_t[kr] < win) continue
                long++
                v = verdict(rbase[kr], rlast[kr]); if (v != "ok") bad = 1
                printf "  (L) %-18s t=%.0f..%.0f s: RSS %.1f -> %.1f MiB (%+.1f, %+.2f MiB/min) %s\n", kr, rbase_t[kr], rlast_t[kr],
                    rbase[kr] / 1048576, rlast[kr] / 1048576, (rlast[kr] - rbase[kr]) / 1048576, (rlast[kr] - rbase[kr]) / 1048576 / ((rlast_t[kr] - rbase_t[kr]) / 60), v
            }
            if (!long) print "  (L) no replica process held a role long enough"
            if (lead_t + fol_t > 0)
                printf "  RSS changes between samples of every replica process past its first 2 min: %+.1f MiB in %.1f min as leader (%+.2f MiB/min), %+.1f MiB in %.1f min as follower (%+.2f MiB/min)\n",
                    lead_d / 1048576, lead_t / 60, lead_t ? lead_d / 1048576 / (lead_t / 60) : 0, fol_d / 1048576, fol_t / 60, fol_t ? fol_d / 1048576 / (fol_t / 60) : 0
            print (bad ? "  => NOT FLAT" : "  => flat")
            exit bad
        }' "$dir/samples.csv" || flat=0
    awk -F, '$2 == "load" && $4 != "" { if (!f) { f = $4; ft = $1 } l = $4; lt = $1 }
             END { if (f) printf "  (load generator RSS, not judged: %.1f MiB at t=%s, %.1f MiB at t=%s)\n", f / 1024, ft, l / 1024, lt }' "$dir/samples.csv"
    if [[ -s "$dir/archive.txt" ]]; then
        echo "journal (db + wal) without the goal_archive table's pages (dbstat, live), minute $warm_min -> end:"
        awk -v pct="$flat_pct" -v mb="$flat_mb" '
            { v = ($4 < 0) ? -1 : $5 - $4; if ($2 == "warm") w[$3] = v; else if ($2 == "end") e[$3] = v; a[$2, $3] = $4 }
            END { for (r in w) if (r in e) {
                      l = w[r] * pct / 100; if (l < mb * 1048576) l = mb * 1048576
                      printf "  %s %.1f -> %.1f MiB (%+.1f) %s; goal_archive %.1f -> %.1f MiB\n", r, w[r] / 1048576, e[r] / 1048576,
                          (e[r] - w[r]) / 1048576, (w[r] >= 0 && e[r] - w[r] <= l) ? "ok" : "GROWS", a["warm", r] / 1048576, a["end", r] / 1048576 } }' \
            "$dir/archive.txt" | sort
    fi
    if [[ -s "$dir/journal_tables.txt" ]]; then
        echo "journal tables at the end (bytes, pages; $dir/journal_tables.txt has minute $warm_min too):"
        awk '/^--- end/{ on = 1; print "  " $3; next } /^--- /{ on = 0 } on { gsub(/\|/, " "); print "    " $0 }' "$dir/journal_tables.txt"
    fi
    ((load_rc == 0)) || { ok=0; reasons+=("load generator exit code $load_rc"); }
    [[ "$lost_total" == 0 ]] || { ok=0; reasons+=("lost_total=${lost_total:-unknown}"); }
    ((unexpected == 0)) || { ok=0; reasons+=("$unexpected unexpected replica exits"); }
    ((flat)) || { ok=0; reasons+=("RSS or journal not flat"); }
    if ((ok)); then echo "PASS"; else echo "FAIL: ${reasons[*]}"; fi
    } | tee "$dir/summary.txt"
    grep -q '^PASS$' "$dir/summary.txt"
}

minutes=30
rate=1000
kill_every_s=120
sample_every_s=30
domain=231
out=""
build="$repo/build"
reorgd_src=""
load_src=""
warm_min=5
flat_pct=10
flat_mb=8
summarize_dir=""

while (($#)); do
    case "$1" in
        --minutes) minutes="${2-}"; shift 2 || bad_usage "--minutes needs a value" ;;
        --rate) rate="${2-}"; shift 2 || bad_usage "--rate needs a value" ;;
        --kill-every-s) kill_every_s="${2-}"; shift 2 || bad_usage "--kill-every-s needs a value" ;;
        --sample-every-s) sample_every_s="${2-}"; shift 2 || bad_usage "--sample-every-s needs a value" ;;
        --domain) domain="${2-}"; shift 2 || bad_usage "--domain needs a value" ;;
        --out) out="${2-}"; shift 2 || bad_usage "--out needs a value" ;;
        --build) build="${2-}"; shift 2 || bad_usage "--build needs a value" ;;
        --reorgd) reorgd_src="${2-}"; shift 2 || bad_usage "--reorgd needs a value" ;;
        --load) load_src="${2-}"; shift 2 || bad_usage "--load needs a value" ;;
        --warm-min) warm_min="${2-}"; shift 2 || bad_usage "--warm-min needs a value" ;;
        --flat-pct) flat_pct="${2-}"; shift 2 || bad_usage "--flat-pct needs a value" ;;
        --flat-mb) flat_mb="${2-}"; shift 2 || bad_usage "--flat-mb needs a value" ;;
        --summarize) summarize_dir="${2-}"; shift 2 || bad_usage "--summarize needs a value" ;;
        -h|--help) usage; exit 0 ;;
        *) bad_usage "unknown argument '$1'" ;;
    esac
done

if [[ -n "$summarize_dir" ]]; then
    [[ -r "$summarize_dir/params.sh" && -r "$summarize_dir/samples.csv" ]] || die "$summarize_dir is not a finished run's --out dir"
    summarize "$summarize_dir"
    exit
fi
is_uint() { [[ "$1" =~ ^(0|[1-9][0-9]{0,8})$ ]]; } # no leading 0: bash reads 010 as octal
is_uint "$minutes" && ((minutes >= 1 && minutes <= 1440)) || bad_usage "--minutes must be 1..1440"
is_uint "$rate" && ((rate >= 2 && rate <= 100000)) || bad_usage "--rate must be 2..100000"
is_uint "$kill_every_s" || bad_usage "--kill-every-s must be a whole number"
is_uint "$sample_every_s" && ((sample_every_s >= 1)) || bad_usage "--sample-every-s must be >= 1"
is_uint "$domain" && ((domain <= 232)) || bad_usage "--domain must be 0..232"
is_uint "$warm_min" && ((warm_min < minutes)) || bad_usage "--warm-min must be below --minutes"
is_uint "$flat_pct" || bad_usage "--flat-pct must be a whole number"
is_uint "$flat_mb" || bad_usage "--flat-mb must be a whole number"

[[ -n "$reorgd_src" ]] || reorgd_src="$build/services/reorg/app/cadre-reorgd"
[[ -n "$load_src" ]] || load_src="$build/test/bench/reorgd_load"
org="$repo/config/organizations/ied.yaml"
[[ -x "$reorgd_src" ]] || die "$reorgd_src not found (cmake --build $build --target cadre-reorgd)"
[[ -x "$load_src" ]] || die "$load_src not found (cmake --build $build --target reorgd_load; needs -DCADRE_BUILD_BENCHMARKS=ON)"
[[ -r "$org" ]] || die "$org not found"
"$load_src" --help | grep -q -- '--rate' || die "$load_src has no --rate"
have_sqlite=0
command -v sqlite3 >/dev/null && have_sqlite=1

total_s=$((minutes * 60))
warm_s=$((warm_min * 60))
replicas=(r1 r2 r3)
export CYCLONEDDS_URI="file://$repo/config/cyclonedds/loopback.xml"

# --- dirs and cleanup -------------------------------------------------------------------------
if [[ -n "$out" ]]; then
    if [[ -e "$out" ]]; then
        [[ -d "$out" && -z "$(ls -A "$out")" ]] || die "--out $out exists and is not an empty directory"
    fi
    mkdir -p "$out"
    out="$(cd "$out" && pwd)"
else
    out="$(mktemp -d "${TMPDIR:-/tmp}/reorgd-soak.XXXXXX")"
fi

declare -A pid=()    # replica -> its current pid (empty while down)
load_pid=""
watchdog=""
work="$(mktemp -d "${TMPDIR:-/tmp}/reorgd-soak-work.XXXXXX")"

# The watchdog reads the live pids from this file (they change with every restart).
write_pids() {
    local r
    { for r in "${replicas[@]}"; do [[ -n "${pid[$r]-}" ]] && echo "${pid[$r]}"; done
      [[ -n "$load_pid" ]] && echo "$load_pid"; } >"$work/pids.tmp" || true
    mv -f "$work/pids.tmp" "$work/pids"
}

stop_pids() { # TERM, then KILL whatever is left after 5 s; reaps each
    local p deadline=$((SECONDS + 5))
    for p in "$@"; do kill -TERM "$p" 2>/dev/null || true; done
    for p in "$@"; do
        while kill -0 "$p" 2>/dev/null && ! is_zombie "$p" && ((SECONDS < deadline)); do sleep 0.1; done
        kill -KILL "$p" 2>/dev/null || true
        wait "$p" 2>/dev/null || true
    done
}

cleanup() {
    local rc=$?
    trap - EXIT INT TERM HUP
    local r all=()
    [[ -n "$watchdog" ]] && kill -KILL "$watchdog" 2>/dev/null || true
    [[ -n "$load_pid" ]] && all+=("$load_pid")
    for r in "${replicas[@]}"; do [[ -n "${pid[$r]-}" ]] && all+=("${pid[$r]}"); done
    ((${#all[@]})) && stop_pids "${all[@]}"
    [[ -n "$work" && -d "$work" ]] && rm -rf -- "$work"
    echo "$prog: results in $out" >&2
    exit "$rc"
}
trap cleanup EXIT
trap 'echo "$prog: interrupted" >&2; exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

cp "$reorgd_src" "$work/cadre-reorgd"
cp "$load_src" "$work/reorgd_load"
reorgd="$work/cadre-reorgd"
load="$work/reorgd_load"
: >"$work/pids"

# If this script dies without running cleanup() (SIGKILL), the watchdog stops the children
# within about 1 s and removes the temp dir. As an asynchronous command of a non-interactive
# shell it ignores Ctrl-C.
parent=$$
(
    trap '' TERM
    while kill -0 "$parent" 2>/dev/null; do sleep 1; done
    xargs -r kill -KILL <"$work/pids" 2>/dev/null || true
    sleep 0.5
    rm -rf -- "$work"
) </dev/null >/dev/null 2>&1 &
watchdog=$!
disown "$watchdog"

# --- helpers ----------------------------------------------------------------------------------
# Builtins only where it runs every tick: on a loaded 2-core machine each fork waits for a core.
t0_ms=0
now_ms() { local t=$EPOCHREALTIME; echo $((10#${t/./} / 1000)); }
elapsed_s() { local t=$EPOCHREALTIME d; d=$((10#${t/./} / 1000 - t0_ms)); printf '%d.%d' $((d / 1000)) $((d % 1000 / 100)); }
note() { # the timeline: events.log and stderr
    local line
    line="$(date -u +%H:%M:%S) t=$(elapsed_s) $*"
    echo "$line" >>"$out/events.log"
    echo "$prog: $line" >&2
}
is_zombie() { # also true when it is gone; comm of our programs has no blanks
    local s
    read -r _ _ s _ <"/proc/$1/stat" 2>/dev/null || return 0
    [[ "$s" == Z ]]
}
alive() { [[ -n "$1" ]] && kill -0 "$1" 2>/dev/null && ! is_zombie "$1"; }

start_replica() {
    local r=$1
    echo "=== $prog: start $r at $(date -u +%H:%M:%S.%N | cut -c1-12) UTC" >>"$out/$r.log"
    # setsid: a Ctrl-C at the terminal reaches this script, not the replicas; cleanup() stops them.
    setsid "$reorgd" --org "$org" --replica-id "$r" --replicas r1,r2,r3 --journal "$work/$r.db" \
        --domain "$domain" >>"$out/$r.log" 2>&1 </dev/null &
    pid[$r]=$!
    write_pids
}

# "rN T": the replica that logged the highest term as leader and has not logged losing it
# since; nothing when there is none (no leader yet, or it stepped down).
current_leader() {
    local best
    best="$(grep -h -o 'replica r[0-9]* is leader in term [0-9]*' "$out"/r[123].log 2>/dev/null |
        awk '{ if ($7 + 0 > t) { t = $7 + 0; r = $2 } } END { if (t > 0) print r, t }')" || true
    [[ -n "$best" ]] || return 0
    local r=${best% *} t=${best#* }
    grep -q "replica $r is no longer leader of term $t " "$out/$r.log" 2>/dev/null && return 0
    echo "$best"
}

file_bytes() { stat -c %s "$1" 2>/dev/null || echo 0; }
rss_kb() {
    local k v _
    while read -r k v _; do [[ "$k" == VmRSS: ]] && { echo "$v"; return 0; }; done <"/proc/$1/status" 2>/dev/null || true
}

leader_term=0
sample() {
    local t r p rss role lr="" lt load1 db wal
    t="$(elapsed_s)"
    read -r load1 _ </proc/loadavg
    read -r lr lt < <(current_leader; echo) || true
    [[ -n "${lt:-}" ]] && leader_term=$lt
    for r in "${replicas[@]}"; do
        p="${pid[$r]-}"
        rss=""
        role=down
        if alive "$p"; then
            rss="$(rss_kb "$p")"
            role=follower
            [[ "$r" == "${lr:-}" ]] && role=leader
        fi
        db="$(file_bytes "$work/$r.db")"
        wal="$(file_bytes "$work/$r.db-wal")"
        echo "$t,$r,${p:-},${rss:-},$((db + wal)),$leader_term,$role,$load1,$wal" >>"$out/samples.csv"
    done
    if alive "$load_pid"; then
        echo "$t,load,$load_pid,$(rss_kb "$load_pid"),0,$leader_term,load,$load1,0" >>"$out/samples.csv"
    fi
}

table_sizes() { # bytes per SQLite table of each journal (dbstat), read-only
    ((have_sqlite)) || return 0
    local label=$1 r
    for r in "${replicas[@]}"; do
        [[ -f "$work/$r.db" ]] || continue
        {
            echo "--- $label $r ($(date -u +%H:%M:%S) UTC)"
            timeout 60 sqlite3 -readonly "$work/$r.db" \
                "SELECT name, SUM(pgsize) AS bytes, COUNT(*) AS pages FROM dbstat GROUP BY name ORDER BY bytes DESC;" \
                2>&1 || echo "(sqlite3 failed)"
            timeout 60 sqlite3 -readonly "$work/$r.db" "SELECT 'goal_archive rows', COUNT(*) FROM goal_archive;" 2>&1 || true
        } >>"$out/journal_tables.txt"
        # "archive LABEL rN ARCHIVE_BYTES DB+WAL_BYTES" for the summary
        echo "archive $2 $r $(timeout 60 sqlite3 -readonly "$work/$r.db" \
            "SELECT COALESCE(SUM(pgsize), 0) FROM dbstat WHERE name = 'goal_archive';" 2>/dev/null || echo -1) \
            $(($(file_bytes "$work/$r.db") + $(file_bytes "$work/$r.db-wal")))" >>"$out/archive.txt"
    done
}

# --- start ------------------------------------------------------------------------------------
echo "t_s,replica,pid,rss_kb,journal_bytes,term,role,load1,wal_bytes" >"$out/samples.csv"
echo "t_s,killed,pid,term,new_leader,new_term,elected_ms" >"$out/kills.csv"
load_start="$(cut -d' ' -f1-3 /proc/loadavg)"
t0_ms=$(now_ms)
note "start: $minutes min, rate $rate/s, kill every ${kill_every_s}s, sample every ${sample_every_s}s, domain $domain, load average $load_start, out $out, journals in $work"
for r in "${replicas[@]}"; do start_replica "$r"; done

deadline=$((SECONDS + 30))
lead=""
while ((SECONDS < deadline)); do
    for r in "${replicas[@]}"; do
        alive "${pid[$r]}" || { tail -n 20 "$out/$r.log" >&2; die "replica $r exited during start-up"; }
    done
    lead="$(current_leader)"
    [[ -n "$lead" ]] && break
    sleep 0.2
done
[[ -n "$lead" ]] || die "no leader within 30 s (see $out/r*.log)"
note "leader: $lead"

setsid "$load" --domain "$domain" --mode rate --kind cycle --rate "$rate" --seconds "$total_s" \
    --warmup-s 1 >"$out/load.log" 2>&1 </dev/null &
load_pid=$!
write_pids
t0_ms=$(now_ms)
note "load generator started (pid $load_pid): t = 0"

# --- the run ----------------------------------------------------------------------------------
kills=0
unexpected=0
tables_done=0
pending_kill=""      # "t_s killed pid term kill_ms" while waiting for the next leader
declare -A restart_at=()  # replica -> ms at which to start it again (1 s after it went down)
next_sample=0
next_kill=$kill_every_s
((kill_every_s > 0)) || next_kill=$((total_s + 1))
load_done=0

while :; do
    now=$(now_ms)
    t_ms=$((now - t0_ms))
    ((t_ms <= (total_s + 5) * 1000)) || break # bound: the last sample is due at total_s
    # Restarts that are due (SIGKILLed leaders and replicas that exited by themselves).
    for r in "${replicas[@]}"; do
        if [[ -n "${restart_at[$r]-}" ]] && ((now >= restart_at[$r])); then
            unset "restart_at[$r]"
            start_replica "$r"
            note "restarted $r (pid ${pid[$r]})"
        elif [[ -n "${pid[$r]}" ]] && ! alive "${pid[$r]}"; then
            rc=0
            wait "${pid[$r]}" 2>/dev/null || rc=$?
            ((unexpected += 1))
            note "UNEXPECTED: $r (pid ${pid[$r]}) exited with code $rc; restarting it in 1 s"
            pid[$r]=""
            write_pids
            restart_at[$r]=$((now + 1000))
        fi
    done
    # A new leader after a kill?
    if [[ -n "$pending_kill" ]]; then
        read -r pk_t pk_r pk_pid pk_term pk_ms <<<"$pending_kill"
        read -r nl nt < <(current_leader; echo) || true
        if [[ -n "${nt:-}" ]] && ((nt > pk_term)); then
            echo "$pk_t,$pk_r,$pk_pid,$pk_term,$nl,$nt,$((now - pk_ms))" >>"$out/kills.csv"
            note "new leader $nl in term $nt, $((now - pk_ms)) ms after the kill"
            pending_kill=""
        elif ((now - pk_ms > 60000)); then
            echo "$pk_t,$pk_r,$pk_pid,$pk_term,,," >>"$out/kills.csv"
            note "NO new leader within 60 s of killing $pk_r"
            pending_kill=""
        fi
    fi
    # The load generator ends by itself a few seconds after total_s (its set-up + warm-up).
    if ! alive "$load_pid"; then
        ((t_ms >= total_s * 1000)) || note "the load generator ended early (see $out/load.log)"
        load_done=1
        break
    fi
    if ((t_ms >= next_sample * 1000)); then
        sample
        if ((!tables_done && next_sample >= warm_s)); then table_sizes "minute $warm_min" warm; tables_done=1; fi
        if ((next_sample >= total_s)); then table_sizes "end@t=${total_s}s" end; break; fi # the last sample
        next_sample=$((next_sample + sample_every_s))
        ((next_sample <= total_s)) || next_sample=$total_s
    fi
    if ((t_ms >= next_kill * 1000)); then
        next_kill=$((next_kill + kill_every_s))
        if [[ -n "$pending_kill" ]]; then
            note "skipped a kill: still no new leader after the last one"
        else
            read -r lr lt < <(current_leader; echo) || true
            if [[ -z "${lr:-}" ]] || ! alive "${pid[$lr]}"; then
                note "skipped a kill: no live leader in the logs"
            else
                kp=${pid[$lr]}
                kill -KILL "$kp"
                wait "$kp" 2>/dev/null || true
                kms=$(now_ms)
                pid[$lr]=""
                write_pids
                restart_at[$lr]=$((kms + 1000))
                ((kills += 1))
                pending_kill="$(elapsed_s) $lr $kp $lt $kms"
                note "killed leader $lr (pid $kp, term $lt)"
            fi
        fi
    fi
    sleep 0.2
done

# --- the end ----------------------------------------------------------------------------------
if ((!load_done)); then
    deadline=$((SECONDS + 90)) # its set-up (at most 30 s), warm-up and the final seconds
    while alive "$load_pid" && ((SECONDS < deadline)); do sleep 0.5; done
fi
load_rc=0
if alive "$load_pid"; then
    note "the load generator did not end within 90 s of the end: stopping it"
    stop_pids "$load_pid"
    load_rc=124
else
    wait "$load_pid" 2>/dev/null || load_rc=$?
fi
load_pid=""
write_pids
load_end="$(cut -d' ' -f1-3 /proc/loadavg)"
note "load generator exit code $load_rc; load average $load_end"
alive_at_end=()
for r in "${replicas[@]}"; do
    if [[ -n "${pid[$r]}" ]] && alive "${pid[$r]}"; then alive_at_end+=("${pid[$r]}"); fi
done
((${#alive_at_end[@]})) && stop_pids "${alive_at_end[@]}"
for r in "${replicas[@]}"; do pid[$r]=""; done
write_pids
table_sizes "after stop" stop

# --- summary ----------------------------------------------------------------------------------
{
    printf 'minutes=%q rate=%q kill_every_s=%q sample_every_s=%q domain=%q warm_min=%q flat_pct=%q flat_mb=%q\n' \
        "$minutes" "$rate" "$kill_every_s" "$sample_every_s" "$domain" "$warm_min" "$flat_pct" "$flat_mb"
    printf 'load_start=%q load_end=%q load_rc=%q kills=%q unexpected=%q have_sqlite=%q cores=%q\n' \
        "$load_start" "$load_end" "$load_rc" "$kills" "$unexpected" "$have_sqlite" "$(nproc)"
} >"$out/params.sh"
summarize "$out"
