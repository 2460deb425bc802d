#!/usr/bin/env bash
# The default build links no system BLAS/LAPACK and no Fortran runtime (issue: a Rust toolchain
# and nothing else): neither the binary nor any test executable, and no -src crate in the
# default feature graph. Run after `cargo test --release`.
set -euo pipefail
cd "$(dirname "$0")/.."
if cargo tree --workspace -e features --prefix none | grep -E '^(openblas-src|openblas-build|netlib-src|intel-mkl-src|accelerate-src) '; then
    echo "a system BLAS/LAPACK crate is in the default build" >&2
    exit 1
fi
found=0
for exe in target/release/armhand $(find target/release/deps -maxdepth 1 -type f -executable ! -name '*.so' ! -name '*.d'); do
    if ldd "$exe" 2>/dev/null | grep -E 'lib(openblas|gfortran|lapack|blas)'; then
        echo "$exe links a system BLAS/LAPACK" >&2
        found=1
    fi
done
exit $found
