#!/usr/bin/env bash
# The certificate's LMI solver (Clarabel's SDP cone) links LAPACK/BLAS: Debian's OpenBLAS,
# statically (libopenblas.a), which needs libgfortran. Idempotent; run as root.
set -euo pipefail
if ! dpkg -s libopenblas-dev libgfortran-12-dev >/dev/null 2>&1; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends libopenblas-dev libgfortran-12-dev
fi
