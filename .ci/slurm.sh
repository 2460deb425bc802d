#!/usr/bin/env bash
# CI step: the Slurm path of a sweep on a real one-node Slurm (tools/slurm/test-local.sh: it
# installs slurm-wlm and munge with apt-get, starts its own daemons and stops them at the end).
# Skips, saying so, where Slurm cannot be installed (not root, no apt-get).
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== Slurm system test (tools/slurm/test-local.sh) =="
cargo build --release --locked -p armhand-cli
ARMHAND=$PWD/target/release/armhand tools/slurm/test-local.sh
