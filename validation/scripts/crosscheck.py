#!/usr/bin/env python3
"""Independent solve of the conic programs exported by the VES physics core.

Each input JSON file is `ves_physics::sim::ConicProblem` (serde): minimize 1/2 x'Px + q'x
subject to s = b - Ax in K, K = {0}^zero_cone x SOC(3)^soc3_cones, P upper-triangular CSC.
The program is rebuilt in cvxpy and solved with ECOS (an interior-point solver independent of
Clarabel). Output: one JSON object per problem with status, objective, primal x and the cone
duals z in Clarabel's sign convention (P x + q + A'z = 0, z in K*).

usage: crosscheck.py OUT.json PROBLEM.json...
"""
import json
import sys

import cvxpy as cp
import numpy as np
import scipy.sparse as sp


def solve(path):
    d = json.load(open(path))
    n, m = d["n"], d["m"]
    p_up = sp.csc_matrix((d["p_nzval"], d["p_rowval"], d["p_colptr"]), shape=(n, n))
    p = (p_up + p_up.T - sp.diags(p_up.diagonal())).toarray()
    a = sp.csc_matrix((d["a_nzval"], d["a_rowval"], d["a_colptr"]), shape=(m, n))
    q = np.asarray(d["q"])
    b = np.asarray(d["b"])
    nz, ns = d["zero_cone"], d["soc3_cones"]
    x = cp.Variable(n)
    s = b - a @ x
    cons = []
    if nz > 0:
        cons.append(s[:nz] == 0)
    socs = []
    for i in range(ns):
        k = nz + 3 * i
        c = cp.SOC(s[k], s[k + 1:k + 3])
        socs.append(c)
        cons.append(c)
    obj = 0.5 * cp.quad_form(x, cp.psd_wrap(p)) + q @ x
    prob = cp.Problem(cp.Minimize(obj), cons)
    prob.solve(solver=cp.ECOS, abstol=1e-11, reltol=1e-11, feastol=1e-11, max_iters=500)
    xv = np.asarray(x.value).ravel()
    z = np.zeros(m)
    for i, c in enumerate(socs):
        k = nz + 3 * i
        dv = c.dual_value
        z[k] = float(np.asarray(dv[0]).ravel()[0])
        z[k + 1:k + 3] = np.asarray(dv[1]).ravel()
    if nz > 0:
        # cvxpy's sign convention for equality duals differs between versions: take the sign
        # that satisfies the stationarity condition P x + q + A'z = 0.
        y = np.asarray(cons[0].dual_value).ravel()
        best = None
        for sign in (1.0, -1.0):
            zz = z.copy()
            zz[:nz] = sign * y
            r = np.linalg.norm(p @ xv + q + a.T @ zz)
            if best is None or r < best[0]:
                best = (r, zz)
        z = best[1]
    res = np.linalg.norm(p @ xv + q + a.T @ z)
    return {
        "file": path,
        "status": prob.status,
        "objective": float(0.5 * xv @ p @ xv + q @ xv),
        "x": xv.tolist(),
        "z": z.tolist(),
        "stationarity_residual": float(res),
        "solver": "ECOS " + str(cp.installed_solvers().count("ECOS") and __import__("ecos").__version__),
    }


def main():
    out, files = sys.argv[1], sys.argv[2:]
    json.dump([solve(f) for f in files], open(out, "w"))


if __name__ == "__main__":
    main()
