#!/usr/bin/env bash
# Creates (idempotently) the Python virtual environment used by the FMU tests:
# .venv at the repository root with fmpy 0.3.32, lxml (XSD checks), and the other importers:
# ecospy 0.7.2 (C++ co-simulation engine with SSP support; needs libtbb12, installed by
# scripts/setup.sh), fmu-manipulation-toolbox 2.0 (its `fmutool -check` checker) and vtk 9.3.1
# (its vtkXMLPolyDataWriter writes the centrelines of tests/python/test_anatomy_vtk.py),
# dask[distributed] 2026.8.0 (the cluster engine of scripts/sweep_dask.py, tested by
# tests/python/test_sweep_dask.py), mujoco 4.0.0 and matplotlib 3.11.2 (the side-by-side
# benchmark validation/bench/mujoco_compare.py and its test tests/python/test_mujoco_bench.py),
# and for the controller-design example (tests/python/test_controller.py) the Python Control
# Systems Library 0.10.2 (`control`, with scipy) and pythonfmu 0.7.0 (packages the designed
# controller as a co-simulation FMU).
#   scripts/setup-venv.sh            # create or update .venv
#   VES_VENV=/some/dir scripts/setup-venv.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${VES_VENV:-$root/.venv}"
python="${PYTHON:-python3}"
requirements=("fmpy==0.3.32" "lxml" "cvxpy" "ecos" "numpy" # cvxpy, ecos, numpy: validation solver cross-check
    "ecospy==0.7.2" "fmu-manipulation-toolbox==2.0" "vtk==9.3.1"
    "dask[distributed]==2026.8.0" "mujoco==4.0.0" "matplotlib==3.11.2"
    "control==0.10.2" "pythonfmu==0.7.0")

if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
if "$venv/bin/python" - <<'PY' 2>/dev/null
import importlib.metadata as m, sys
sys.exit(0 if m.version("fmpy") == "0.3.32" and m.version("ecospy") == "0.7.2"
         and m.version("fmu-manipulation-toolbox") == "2.0" and m.version("vtk") == "9.3.1"
         and m.version("dask") == "2026.8.0" and m.version("distributed") == "2026.8.0"
         and m.version("mujoco") == "4.0.0" and m.version("matplotlib") == "3.11.2"
         and m.version("control") == "0.10.2" and m.version("pythonfmu") == "0.7.0"
         and all(m.version(p) for p in ("lxml", "cvxpy", "ecos", "numpy")) else 1)
PY
then
    echo "venv $venv: fmpy 0.3.32, ecospy 0.7.2, fmu-manipulation-toolbox 2.0, vtk 9.3.1, dask[distributed] 2026.8.0, mujoco 4.0.0, matplotlib 3.11.2, control 0.10.2, pythonfmu 0.7.0 already installed"
else
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${requirements[@]}"
    echo "venv $venv: installed ${requirements[*]}"
fi
