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
import warnings

import cvxpy as cp
import numpy as np
import scipy.sparse as sp


ECOS_TOLERANCES = (1e-11, 1e-10, 1e-9)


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
    # Objective scale: ECOS's tolerances are absolute in the objective, and the programs'
    # objectives are only ~1e-5..1e-3. Scale by 1/|f*| of the unconstrained minimum
    # f* = -q'P^-1 q / 2 (computed here, independently of Clarabel's answer); the duals scale
    # with the objective and are divided back below.
    fstar = 0.5 * float(q @ np.linalg.lstsq(p, q, rcond=None)[0])  # P may be only semidefinite
    alpha = 1.0 / max(abs(fstar), 1e-12)
    # Explicit Cholesky factor: 1/2 x'Px = 1/2 |L'x|^2. (cvxpy's quad_form + psd_wrap goes
    # through an eigen-decomposition and loses ~2 digits of the duals on these programs.)
    try:
        lt = np.linalg.cholesky(alpha * p).T
    except np.linalg.LinAlgError:
        # Positive semidefinite only: a symmetric square root from the eigen-decomposition.
        w, v = np.linalg.eigh(alpha * p)
        lt = (v * np.sqrt(np.clip(w, 0.0, None))).T
    obj = 0.5 * cp.sum_squares(lt @ x) + (alpha * q) @ x
    prob = cp.Problem(cp.Minimize(obj), cons)
    # Tightest ECOS tolerance that ECOS reports as met ("optimal", not "optimal_inaccurate").
    for tol in ECOS_TOLERANCES:
        prob.solve(solver=cp.ECOS, abstol=tol, reltol=tol, feastol=tol, max_iters=500)
        if prob.status == "optimal":
            break
    xv = np.asarray(x.value).ravel()
    z = np.zeros(m)
    for i, c in enumerate(socs):
        k = nz + 3 * i
        dv = c.dual_value
        z[k] = float(np.asarray(dv[0]).ravel()[0]) / alpha
        z[k + 1:k + 3] = np.asarray(dv[1]).ravel() / alpha
    if nz > 0:
        # cvxpy's sign convention for equality duals differs between versions: take the sign
        # that satisfies the stationarity condition P x + q + A'z = 0.
        y = np.asarray(cons[0].dual_value).ravel() / alpha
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
        "ecos_tolerance": tol,
        "solver": "ECOS " + str(cp.installed_solvers().count("ECOS") and __import__("ecos").__version__),
    }


def main():
    # The tolerance ladder above handles inaccurate solves; keep stderr for real errors.
    warnings.filterwarnings("ignore", message="Solution may be inaccurate")
    out, files = sys.argv[1], sys.argv[2:]
    json.dump([solve(f) for f in files], open(out, "w"))


if __name__ == "__main__":
    main()
