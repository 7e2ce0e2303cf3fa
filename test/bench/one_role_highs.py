#!/usr/bin/python3
"""HiGHS peer for one_role_bench: solves each one-role instance with scipy.optimize.milp.

Usage: one_role_highs.py INSTANCES.jsonl RESULTS.jsonl

Each input line is one instance written by one_role_bench (test/bench/one_role_bench.cpp):
  {"id": N, "agents": A, "roles": R, "classes": C, "k": K, "count": [goals per class],
   "p": [[[potential in 1e-6 units of agent a, role r, class c]]]}
The model is the one cadre's GLPK path uses for a first assignment (no current assignments):
  x[a,r,c] integer goals of class c on agent a in role r, y[a,r] binary, sum_r y[a,r] <= 1,
  x[a,r,c] <= K y[a,r], sum_{a,r} x[a,r,c] <= count[c], sum x[a,.,.] = sum_j w[a,j],
  w[a,j] binary for the j-th goal of a (cost 2j-1, so sum = load^2);
  minimize -M * sum(p/d * x) + sum((2j-1) w), d = gcd of the potentials, M = A*K^2 + 1,
so the oaf is maximized first and the workload (sum of load^2) second, exactly as cadre ranks
them (stability is moot without current assignments). mip_rel_gap = 0. Writes one line per
instance: {"id", "status", "oaf" (1e-6 units), "workload", "ms" (the milp call only)}.
Needs Debian's python3-scipy (1.10: HiGHS 1.2), hence /usr/bin/python3.
"""
import json
import math
import sys
import time

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import lil_matrix


def solve(inst):
    A, R, C, K = inst["agents"], inst["roles"], inst["classes"], inst["k"]
    count = inst["count"]
    p = inst["p"]
    cols = []  # (kind, a, r, c or j)
    for a in range(A):
        for r in range(R):
            if any(p[a][r][c] > 0 and count[c] > 0 for c in range(C)):
                cols.append(("y", a, r, -1))
                for c in range(C):
                    if p[a][r][c] > 0 and count[c] > 0:
                        cols.append(("x", a, r, c))
        for j in range(1, K + 1):
            cols.append(("w", a, -1, j))
    d = 0
    for (kind, a, r, c) in cols:
        if kind == "x":
            d = math.gcd(d, p[a][r][c])
    d = d or 1
    M = A * K * K + 1
    n = len(cols)
    cost = np.zeros(n)
    lb = np.zeros(n)
    ub = np.zeros(n)
    index = {}
    for i, (kind, a, r, c) in enumerate(cols):
        index[(kind, a, r, c)] = i
        if kind == "x":
            cost[i] = -M * (p[a][r][c] // d)
            ub[i] = min(count[c], K)
        elif kind == "y":
            ub[i] = 1
        else:
            cost[i] = 2 * c - 1
            ub[i] = 1
    rows = []
    lo = []
    hi = []

    def row(terms, l, h):
        rows.append(terms)
        lo.append(l)
        hi.append(h)

    for a in range(A):
        ys = [index[("y", a, r, -1)] for r in range(R) if ("y", a, r, -1) in index]
        if len(ys) > 1:
            row([(i, 1.0) for i in ys], -np.inf, 1)
        load = []
        for r in range(R):
            if ("y", a, r, -1) not in index:
                continue
            y = index[("y", a, r, -1)]
            for c in range(C):
                if ("x", a, r, c) in index:
                    x = index[("x", a, r, c)]
                    row([(x, 1.0), (y, -float(K))], -np.inf, 0)
                    load.append((x, 1.0))
        for j in range(1, K + 1):
            load.append((index[("w", a, -1, j)], -1.0))
        row(load, 0, 0)
    for c in range(C):
        xs = [(i, 1.0) for (kind, a, r, cc), i in index.items() if kind == "x" and cc == c]
        if xs:
            row(xs, -np.inf, count[c])
    mat = lil_matrix((len(rows), n))
    for k, terms in enumerate(rows):
        for (i, v) in terms:
            mat[k, i] = v
    start = time.perf_counter()
    res = milp(cost, constraints=LinearConstraint(mat.tocsr(), lo, hi), integrality=np.ones(n),
               bounds=Bounds(lb, ub), options={"mip_rel_gap": 0.0, "presolve": True})
    ms = (time.perf_counter() - start) * 1000.0
    if res.x is None:
        return {"id": inst["id"], "status": int(res.status), "oaf": -1, "workload": -1, "ms": ms}
    x = np.round(res.x).astype(np.int64)
    oaf = 0
    loads = [0] * A
    for i, (kind, a, r, c) in enumerate(cols):
        if kind == "x" and x[i] > 0:
            oaf += int(x[i]) * p[a][r][c]
            loads[a] += int(x[i])
    return {"id": inst["id"], "status": int(res.status), "oaf": oaf,
            "workload": sum(l * l for l in loads), "ms": ms}


def main():
    if len(sys.argv) != 3:
        print(__doc__.splitlines()[2], file=sys.stderr)
        return 2
    with open(sys.argv[1]) as src, open(sys.argv[2], "w") as out:
        for line in src:
            if line.strip():
                out.write(json.dumps(solve(json.loads(line))) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
