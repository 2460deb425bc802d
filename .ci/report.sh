#!/usr/bin/env bash
# The report's browser tests: Debian's Chromium driven headless by playwright-core (from
# tools/report-test/package-lock.json; no browser download, never `playwright install`).
# Idempotent; on a fresh Debian machine as root it installs what it needs. It builds the
# binary, makes four reports (the default run, a run that ends early, one that ends before
# its first sample, one with check, compare and sweep), runs tools/report-test/test/ and
# regenerates docs/report.png.
# Screenshots and the first-render figure (timing.json) go to target/report-test/.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

if ! command -v chromium >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq chromium >/dev/null
fi
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq nodejs npm >/dev/null
fi
(cd tools/report-test && npm ci --no-audit --no-fund --loglevel=error)

cargo build --release -p armhand-cli
bin="$root/target/release/armhand"
work="$root/target/report-test/work"
rm -rf "$work"
mkdir -p "$work"

# 1. The default run, with its page from `run --report`.
"$bin" run --out "$work/default" --report --quiet
# 2. A run that ends early (the arm diverges at t = 1.79 s: an integral gain twice the
#    Routh–Hurwitz limit of the linearised loop), its page from `report`.
cat > "$work/early.toml" <<'TOML'
[arm]
ki = 51682
TOML
rc=0
"$bin" run "$work/early.toml" --out "$work/early" --quiet || rc=$?
if [ "$rc" -ne 3 ]; then
  echo "expected the early run to end with exit 3, got $rc" >&2
  exit 1
fi
"$bin" report "$work/early" --quiet
# 2b. A run that ends before its first sample (the printed sign-of-error branch rule).
printf '[hand]\nbranch = "sign-of-error"\n' > "$work/empty.toml"
rc=0
"$bin" run "$work/empty.toml" --out "$work/empty" --report --quiet || rc=$?
if [ "$rc" -ne 3 ]; then
  echo "expected the sign-of-error run to end with exit 3, got $rc" >&2
  exit 1
fi
# 3. The default run with check, compare and a small sweep beside it.
"$bin" run --out "$work/context" --quiet
"$bin" sweep --samples 64 --out "$work/sweep" --quiet
"$bin" report "$work/context" --check --compare --sweep "$work/sweep" --quiet

cd tools/report-test
REPORT_DEFAULT="$work/default" REPORT_EARLY="$work/early" REPORT_EMPTY="$work/empty" REPORT_CONTEXT="$work/context" \
  SWEEP_DIR="$work/sweep" SHOTS="$root/target/report-test" DOCS_SHOT="$root/docs/report.png" \
  node --test test/
