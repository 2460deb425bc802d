#!/usr/bin/env bash
# The certificate on the system OpenBLAS, the opt-in backend: after the default build (which
# links no system BLAS/LAPACK: .ci/no-system-blas.sh checks it) this installs Debian's OpenBLAS,
# compares armhand-lapack's routines with it one by one, and runs the certificate's tests once
# more with the `openblas` feature (check --json is the same committed fixture on both
# backends: cli_check.rs). Idempotent; run as root.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! dpkg -s libopenblas-dev libgfortran-12-dev >/dev/null 2>&1; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libopenblas-dev libgfortran-12-dev
fi
cargo test --release -p armhand-lapack --features compare-openblas --test openblas
# Its own target folder, so that the default build's artifacts (and later steps) stay as they are.
export CARGO_TARGET_DIR=target/openblas
cargo test --release -p armhand --features openblas --lib check::
cargo test --release -p armhand --features openblas --test certificate
cargo test --release -p armhand-cli --features openblas --test cli_check
ldd target/openblas/release/armhand | grep -q libopenblas || {
    echo "the openblas build does not link libopenblas" >&2
    exit 1
}
