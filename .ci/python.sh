#!/usr/bin/env bash
# CI step: the Python package `armhand` (crates/armhand-py). Idempotent; works on a fresh
# Debian machine as root. Creates its own virtual environment, installs maturin, numpy,
# pytest, pandas, polars, matplotlib, python-control (with scipy) and mujoco from PyPI, builds and installs the package with
# `pip install ./crates/armhand-py` (the README's command), and runs its pytest suite
# against the CLI binary of the same checkout.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! python3 -c "import venv, ensurepip" >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
fi

VENV="${ARMHAND_VENV:-$PWD/target/python-venv}"
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q maturin numpy pytest pandas polars matplotlib "control>=0.10" scipy
# MuJoCo ships wheels for the common platforms; where it cannot be installed, the MuJoCo
# tests skip with that reason.
"$VENV/bin/python" -m pip install -q mujoco || echo "python.sh: mujoco could not be installed; its tests will skip"

cargo build --release -p armhand-cli
"$VENV/bin/python" -m pip install -q --force-reinstall --no-deps ./crates/armhand-py
ARMHAND_BIN="$PWD/target/release/armhand" "$VENV/bin/python" -m pytest -q crates/armhand-py/tests
