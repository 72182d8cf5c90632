#!/usr/bin/env bash
# fmpy test suite of the VesEndoscope FMU:
#   1. creates/updates .venv with fmpy 0.3.32 (scripts/setup-venv.sh),
#   2. builds `ves` and the FMU (`ves fmu build`, release),
#   3. runs tests/python/test_fmu.py (validation, XSD, CS/ME runs, CS == `ves run`, ME vs CS,
#      README snippet).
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
CARGO_TARGET_DIR="$target" VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_rig_fmus.py"
CARGO_TARGET_DIR="$target" "$target/release/ves" fmu build >/dev/null && VES_SSP="$target/fmu/VesRigSystem.ssp" VES_BIN="$target/release/ves" "$venv/bin/python" "$root/tests/python/test_ssp.py"
