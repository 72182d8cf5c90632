#!/usr/bin/env bash
# Installs, idempotently, the system packages the build needs on a fresh Debian/Ubuntu
# machine: libclang (bindgen in fmi-sys generates the FMI 2.0 C bindings at build time) and
# Python's venv module (for the fmpy test venv).
# Safe to run repeatedly; does nothing when everything is present.
set -euo pipefail

have_libclang() {
    # bindgen loads libclang.so at build time.
    ldconfig -p 2>/dev/null | grep -q 'libclang\(-[0-9.]*\)\?\.so' && return 0
    compgen -G "/usr/lib/llvm-*/lib/libclang*.so*" >/dev/null && return 0
    compgen -G "/usr/lib/x86_64-linux-gnu/libclang*.so*" >/dev/null && return 0
    return 1
}

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

# Python's venv module (Debian's system python3 ships it separately as python3-venv).
if python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    echo "setup: python3 venv present"
else
    echo "setup: installing python3-venv (the test command creates .venv with fmpy)"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq python3-venv >/dev/null
fi

if have_libclang; then
    echo "setup: libclang present"
else
    echo "setup: installing libclang-dev (needed by bindgen for the FMI bindings)"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq libclang-dev >/dev/null
    have_libclang || { echo "setup: libclang still missing after install" >&2; exit 1; }
fi
