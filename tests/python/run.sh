#!/usr/bin/env bash
# fmpy test suite of the VesEndoscope FMU:
#   1. creates/updates .venv with fmpy 0.3.32 (scripts/setup-venv.sh),
#   2. builds `ves` and the FMU (`ves fmu build`, release),
#   3. runs tests/python/test_fmu.py (validation, XSD, CS/ME runs, CS == `ves run`, ME vs CS,
#      README snippet), test_rig_fmus.py, test_ssp.py (fmpy's SSP run vs the bridge),
#      test_me_integrators.py (explicit-Euler importer at 1 ms .. 0.1 s, CVode vs CS) and
#      test_importers.py (fmu-manipulation-toolbox's checker, ecospy vs fmpy on each FMU and
#      on VesRigSystem.ssp, a scenario-exact FMU), test_fmi3.py (the FMI 3.0 VesEndoscope of
#      `ves fmu build --fmi 3`: XSD, CS/ME == FMI 2.0 bit for bit, FMU state), test_linearize.py (`ves linearize` files,
#      scripts/ves_linear.py over the FMU's directional derivatives, the FMU's step response
#      against the linear model), test_anatomy_vtk.py (`ves anatomy import` on centrelines
#      written by VTK's vtkXMLPolyDataWriter in every encoding), test_sweep_dask.py
#      (scripts/sweep_dask.py: the example sweep in the FMU on a Dask LocalCluster of 2
#      worker processes == sequential == `ves sweep`), test_mujoco_bench.py (the MuJoCo
#      side-by-side script validation/bench/mujoco_compare.py on a short run: its scene
#      compiles, is stable in contact, both engines push) and test_controller.py (controller
#      design: a python-control design packaged with pythonfmu, swapped into the system with
#      `ves fmu build --controller`, run in fmpy and ecospy and compared with VesController;
#      metrics CSV and figure in $target/controller/).
# Uses $CARGO and $CARGO_TARGET_DIR when set.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
cargo="${CARGO:-cargo}"
target="${CARGO_TARGET_DIR:-$root/target}"
case "$target" in /*) ;; *) target="$root/$target" ;; esac
scripts/setup-venv.sh
venv="${VES_VENV:-$root/.venv}"
"$cargo" build --release -q -p ves --bin ves
fmu="$target/fmu/VesEndoscope.fmu"
CARGO_TARGET_DIR="$target" "$target/release/ves" fmu build --out "$fmu"
VES_FMU="$fmu" VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_fmu.py"
VES_FMU="$fmu" VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_sweep_dask.py"
CARGO_TARGET_DIR="$target" VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_rig_fmus.py"
CARGO_TARGET_DIR="$target" "$target/release/ves" fmu build >/dev/null && VES_SSP="$target/fmu/VesRigSystem.ssp" VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_ssp.py"
VES_FMU="$fmu" "$venv/bin/python" "$root/tests/python/test_me_integrators.py"
exact="$target/fmu/VesEndoscope-motion_insertion.fmu"
CARGO_TARGET_DIR="$target" "$target/release/ves" fmu build --scenario "$root/fmu/endoscope/resources/motion_insertion.toml" --out "$exact" >/dev/null
VES_FMU_DIR="$target/fmu" VES_EXACT_FMU="$exact" "$venv/bin/python" "$root/tests/python/test_importers.py"
# FMI 3.0 (`ves fmu build --fmi 3`, generic and scenario-exact) against FMI 2.0 in fmpy.
fmu3="$target/fmu/VesEndoscope-fmi3.fmu"
exact3="$target/fmu/VesEndoscope-motion_insertion-fmi3.fmu"
CARGO_TARGET_DIR="$target" "$target/release/ves" fmu build --fmi 3 --out "$fmu3" >/dev/null
CARGO_TARGET_DIR="$target" "$target/release/ves" fmu build --fmi 3 --scenario "$root/fmu/endoscope/resources/motion_insertion.toml" --out "$exact3" >/dev/null
VES_FMU="$fmu" VES_FMU3="$fmu3" VES_EXACT_FMU="$exact" VES_EXACT_FMU3="$exact3" "$venv/bin/python" "$root/tests/python/test_fmi3.py"
VES_BIN="$target/release/ves" VES_EXACT_FMU="$exact" VES_SCENARIO="$root/fmu/endoscope/resources/motion_insertion.toml" "$venv/bin/python" "$root/tests/python/test_linearize.py"
VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_anatomy_vtk.py"
VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_mujoco_bench.py"
# Controller design (README "Controller design"); bounded: a hung importer must not hang CI.
CARGO_TARGET_DIR="$target" VES_FMU_DIR="$target/fmu" VES_BIN="$target/release/ves" timeout 1200 "$venv/bin/python" "$root/tests/python/test_controller.py"
