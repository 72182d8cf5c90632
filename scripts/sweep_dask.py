#!/usr/bin/env python3
"""The FMU parameter sweep on a Dask distributed cluster (README, "Parameter sweeps").

`ves sweep SPEC --scenarios DIR` writes every sample's scenario (DIR/sample_NNNNN.toml); this
script runs each one as a Dask task: fmpy simulates the VesEndoscope FMU in co-simulation with
the FMU's `scenario` parameter naming the sample's file and `use_scenario_program` on (the
scenario's drive programs), and the task returns the numbers of `ves sweep`'s default outputs,
computed from the FMU's trainee-metric outputs at the end of the run. One CSV: sample index,
outputs, error.

    ves sweep SPEC --scenarios samples/
    python scripts/sweep_dask.py --fmu target/fmu/VesEndoscope.fmu --scenarios samples/ \\
        --out fmu_sweep.csv                          # a local cluster, one worker process per core
    python scripts/sweep_dask.py ... --scheduler tcp://HOST:8786    # an existing cluster
    python scripts/sweep_dask.py ... --sequential                    # the same runs, one by one

On a cluster of several machines (`dask scheduler` on one, `dask worker tcp://HOST:8786` on
each, every one with Python and fmpy), nothing needs to be copied by hand: this module goes to
the workers with `Client.upload_file`, the FMU's bytes are scattered once to every worker and
each task carries its scenario's text. Each worker process extracts the FMU and reads its
model description once.

The FMU replays the scenario's schedules; a scenario with a scripted expert (`[drive.expert]`)
is driven by `ves run` / `ves sweep` only, so the numbers agree for scenarios without one.
"""
import argparse
import csv
import hashlib
import math
import os
import sys
import tempfile
import tomllib

# The columns, as `ves sweep` names its default outputs (src/sweep.rs, OUTPUTS).
OUTPUTS = ["peak_handle_force", "mean_handle_force", "final_depth", "arc_reached",
           "time_to_cecum", "loop_time", "solver_failures"]
# The FMU outputs they are computed from (at the end of the run).
FMU_VARIABLES = ["peak_push", "peak_pull", "mean_force", "insertion_depth_actual", "arc_reached",
                 "time_to_cecum", "loop_time_fraction", "halved_retries"]

_extracted = {}  # per worker process: FMU hash -> (extracted directory, model description)


def _fmu(fmu_bytes):
    """The FMU extracted and its model description read (and validated) once per process,
    keyed by the FMU's SHA-256: reading the 1600-variable description costs ~0.3 s a run."""
    import fmpy

    key = hashlib.sha256(fmu_bytes).hexdigest()
    if key not in _extracted:
        d = tempfile.mkdtemp(prefix="ves-fmu-")
        path = os.path.join(d, "VesEndoscope.fmu")
        with open(path, "wb") as f:
            f.write(fmu_bytes)
        unzipped = fmpy.extract(path, unzipdir=os.path.join(d, "x"))
        _extracted[key] = (unzipped, fmpy.read_model_description(unzipped, validate=True))
    return _extracted[key]


def outputs_of(last):
    """`ves sweep`'s default outputs from the FMU's outputs at the end of a run (`last`: name
    -> value), defined as src/run_stats.rs and src/sweep.rs define them."""
    push, pull = float(last["peak_push"]), float(last["peak_pull"])
    largest = push if push >= pull else -pull
    return {
        # The largest push or pull, signed; none yet (never above 0) is NaN as in RunStats.
        "peak_handle_force": largest if largest != 0.0 else math.nan,
        "mean_handle_force": float(last["mean_force"]),
        "final_depth": float(last["insertion_depth_actual"]),
        "arc_reached": float(last["arc_reached"]),
        "time_to_cecum": float(last["time_to_cecum"]),
        # The FMU gives the fraction of the elapsed time: back to seconds (to rounding).
        "loop_time": float(last["loop_time_fraction"]) * float(last["time"]),
        "solver_failures": float(last["halved_retries"]),
    }


def run_sample(fmu_bytes, index, scenario_text):
    """One sample in the FMU (co-simulation, one communication step over the whole run: the FMU
    takes the scenario's internal steps). Returns (index, outputs or None, error, worker pid)."""
    from fmpy import simulate_fmu

    try:
        scenario = tomllib.loads(scenario_text)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, f"sample_{index:05}.toml")
            with open(path, "w") as f:
                f.write(scenario_text)
            duration = float(scenario["duration"])
            unzipped, md = _fmu(fmu_bytes)
            res = simulate_fmu(unzipped, validate=False, model_description=md, fmi_type="CoSimulation",
                               start_values={"scenario": path, "use_scenario_program": True},
                               stop_time=duration, output_interval=duration,
                               output=FMU_VARIABLES)
        last = {n: res[n][-1] for n in res.dtype.names}
        if abs(last["time"] - duration) > 1e-9 * max(1.0, duration):
            raise RuntimeError(f"the FMU stopped at t = {last['time']} s of {duration} s")
        return index, outputs_of(last), "", os.getpid()
    except Exception as e:  # a failed run is a row with its error; the sweep goes on
        return index, None, f"{type(e).__name__}: {e}".replace("\n", " "), os.getpid()


def read_samples(directory):
    """(index, scenario text) of every DIR/sample_NNNNN.toml, by index."""
    out = []
    for name in sorted(os.listdir(directory)):
        if name.startswith("sample_") and name.endswith(".toml"):
            with open(os.path.join(directory, name)) as f:
                out.append((int(name[len("sample_"):-len(".toml")]), f.read()))
    if not out:
        raise SystemExit(f"no sample_NNNNN.toml in {directory} (write them with `ves sweep SPEC --scenarios {directory}`)")
    return out


def run_sweep(fmu_path, samples, client=None):
    """Runs `samples` ((index, text) pairs) on the Dask `client`'s workers, or in this process
    when `client` is None; returns the results by index."""
    with open(fmu_path, "rb") as f:
        fmu_bytes = f.read()
    if client is None:
        results = [run_sample(fmu_bytes, i, t) for i, t in samples]
    else:
        client.upload_file(os.path.abspath(__file__))  # the workers import this module
        import sweep_dask as remote  # the uploaded module (its functions pickle by name)

        fmu = client.scatter(fmu_bytes, broadcast=True)
        futures = client.map(remote.run_sample, [fmu] * len(samples), [i for i, _ in samples],
                             [t for _, t in samples], pure=False)
        results = client.gather(futures)
    return sorted(results, key=lambda r: r[0])


def write_csv(path, results):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["sample", *OUTPUTS, "error"])
        for index, out, error, _ in results:
            w.writerow([index, *([repr(out[o]) for o in OUTPUTS] if out else [""] * len(OUTPUTS)),
                        error])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", required=True, help="VesEndoscope.fmu (`ves fmu build`)")
    ap.add_argument("--scenarios", required=True, help="directory of `ves sweep SPEC --scenarios DIR`")
    ap.add_argument("--out", default="fmu_sweep.csv", help="output CSV")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    g.add_argument("--workers", type=int, default=os.cpu_count(),
                   help="worker processes of the local cluster (default: the cores)")
    g.add_argument("--sequential", action="store_true", help="no Dask: run in this process")
    a = ap.parse_args()
    samples = read_samples(a.scenarios)
    if a.sequential:
        results = run_sweep(a.fmu, samples)
    else:
        from dask.distributed import Client, LocalCluster

        if a.scheduler:
            with Client(a.scheduler) as client:
                results = run_sweep(a.fmu, samples, client)
        else:
            with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True) as cluster, \
                    Client(cluster) as client:
                results = run_sweep(a.fmu, samples, client)
    write_csv(a.out, results)
    failed = sum(1 for r in results if r[2])
    print(f"{len(results)} samples ({failed} failed) on {len({r[3] for r in results})} "
          f"process(es) -> {a.out}")


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
