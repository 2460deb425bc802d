#!/usr/bin/env bash
# CI step: the Python package `armhand` (crates/armhand-py). Idempotent; works on a fresh
# Debian machine as root. Creates its own virtual environment, installs maturin, numpy,
# pytest, pandas, polars, matplotlib, python-control (with scipy) and mujoco from PyPI,
# builds and installs the package with `pip install ./crates/armhand-py` (the README's
# command), and runs its pytest suite against the CLI binary of the same checkout; then
# builds the manylinux2014 wheel (maturin with zig and auditwheel from PyPI), checks its tag
# and runs it from a fresh venv.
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

# The manylinux wheel (docs/python.md, "A wheel for other machines"). The default build links
# no system library but glibc (pure-Rust LAPACK), so maturin linking with zig against glibc
# 2.17 makes a manylinux2014 wheel on any Linux host; auditwheel must find it consistent with
# that tag, and it must install (numpy from PyPI) and import in a fresh venv. Built for an
# explicit target, it compiles the dependencies once more: 19 min on the loaded 2-core
# machine from nothing (8.5 min of CPU), seconds when warm.
"$VENV/bin/python" -m pip install -q ziglang auditwheel
WHEELS="${CARGO_TARGET_DIR:-$PWD/target}/wheels-manylinux"
rm -rf "$WHEELS"
(cd crates/armhand-py && PATH="$VENV/bin:$PATH" "$VENV/bin/maturin" build --release --zig \
    --compatibility manylinux2014 --out "$WHEELS")
WHEEL=$(ls "$WHEELS"/armhand-*.whl)
"$VENV/bin/auditwheel" show "$WHEEL" | tee "$WHEELS/auditwheel.txt"
grep -q '"manylinux_2_17_' "$WHEELS/auditwheel.txt"
python3 -m venv "$WHEELS/venv"
"$WHEELS/venv/bin/python" -m pip install -q "$WHEEL"
(cd / && "$WHEELS/venv/bin/python" -c 'import armhand; r = armhand.run(); assert r.completed, r.outcome; print("manylinux wheel:", armhand.__file__, r.outcome["message"])')
