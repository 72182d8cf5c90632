#!/usr/bin/env python3
"""The FMU sweep on a Dask cluster (scripts/sweep_dask.py; run by tests/python/run.sh).

Starts a Dask LocalCluster of 2 worker processes, runs the shipped example sweep
(validation/sweeps/fig12_friction.toml: 6 samples of the Fig. 12 case, 3 s simulated each) in the
VesEndoscope FMU on it, and checks that the results are identical to the same sweep run
sequentially in this process, and to `ves sweep`'s CSV of the same spec: the FMU in co-simulation
takes the scenario's internal steps, the same steps as `ves run` (tests/python/test_fmu.py checks
CS == `ves run` step by step), so every number is the same double but `loop_time`, which the FMU
gives as a fraction of the elapsed time (there: equal to a relative 1e-12).

Environment: VES_FMU (the .fmu), VES_BIN (the `ves` binary). Exits non-zero on a failed check.
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

from checks import check, failures, finish, timed  # tests/python helper

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import sweep_dask  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

FMU = os.environ["VES_FMU"]
VES = os.environ["VES_BIN"]
SPEC = os.path.join(ROOT, "validation", "sweeps", "fig12_friction.toml")

def same(a, b):
    """Bit-for-bit the same double (NaN equals NaN)."""
    return (math.isnan(a) and math.isnan(b)) or a == b


def main():
    with tempfile.TemporaryDirectory() as d:
        samples_dir = os.path.join(d, "samples")
        subprocess.run([VES, "sweep", SPEC, "--scenarios", samples_dir], check=True,
                       stdout=subprocess.DEVNULL)
        ves_csv = os.path.join(d, "sweep.csv")
        _, t_ves = timed(subprocess.run, [VES, "sweep", SPEC, "--out", ves_csv, "--quiet", "--jobs", "2"],
                         check=True, stdout=subprocess.DEVNULL)
        with open(ves_csv) as f:
            ves_rows = {int(r["sample"]): r for r in csv.DictReader(f)}
        samples = sweep_dask.read_samples(samples_dir)
        check([i for i, _ in samples] == sorted(ves_rows) and 4 <= len(samples) <= 8,
              f"`ves sweep --scenarios` wrote the {len(samples)} samples of the CSV")

        seq, t_seq = timed(sweep_dask.run_sweep, FMU, samples)
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            pids = set(client.run(os.getpid).values())
            check(len(pids) == 2 and os.getpid() not in pids,
                  f"LocalCluster of 2 worker processes (pids {sorted(pids)}, test {os.getpid()})")
            dist, t_dist = timed(sweep_dask.run_sweep, FMU, samples, client)
        used = {r[3] for r in dist}
        check(used == pids, f"the tasks ran on both workers ({len(used)} process(es))")
        for name, res in [("sequential", seq), ("Dask", dist)]:
            errors = [(r[0], r[2]) for r in res if r[2]]
            check(not errors, f"{name}: every FMU run succeeded {errors}")
        if failures:
            sys.exit(1)

        check([r[0] for r in dist] == [r[0] for r in seq], "Dask and sequential: the same samples")
        diff = [(r[0], o) for r, s in zip(dist, seq) for o in sweep_dask.OUTPUTS
                if not same(r[1][o], s[1][o])]
        check(not diff, f"Dask results identical to the sequential run (every output bit-for-bit) {diff}")

        worst = {}
        for i, out, _, _ in seq:
            row = ves_rows[i]
            for o in sweep_dask.OUTPUTS:
                a, b = out[o], float(row[o])
                if o == "loop_time":
                    ok = abs(a - b) <= 1e-12 * max(1.0, abs(b))
                else:
                    ok = same(a, b)
                if not ok:
                    worst[(i, o)] = (a, b)
        check(not worst, f"FMU sweep equals `ves sweep` (bit-for-bit; loop_time to 1e-12) {worst}")
        moved = {round(float(r["arc_reached"]), 6) for r in ves_rows.values()}
        check(len(moved) == len(ves_rows), f"the samples differ ({len(moved)} distinct arc_reached)")

        # The command line of the recipe (in this process: the cluster path is checked above).
        fmu_csv = os.path.join(d, "fmu_sweep.csv")
        p = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "sweep_dask.py"), "--fmu", FMU,
                            "--scenarios", samples_dir, "--out", fmu_csv, "--sequential"],
                           capture_output=True, text=True)
        check(p.returncode == 0, f"scripts/sweep_dask.py --sequential: {p.stdout.strip()} {p.stderr[-500:]}")
        if p.returncode == 0:
            with open(fmu_csv) as f:
                rows = list(csv.DictReader(f))
            check(len(rows) == len(samples) and all(
                same(float(r[o]), s[1][o]) for r, s in zip(rows, seq) for o in sweep_dask.OUTPUTS),
                "its CSV holds the same numbers")

    print(f"timings: ves sweep --jobs 2 {t_ves:.2f} s, FMU sequential {t_seq:.2f} s, "
          f"FMU on 2 Dask workers {t_dist:.2f} s ({len(samples)} samples)")
    finish("Dask sweep")


# Dask starts its worker processes by spawning: they import this file, so nothing runs at import.
if __name__ == "__main__":
    main()
