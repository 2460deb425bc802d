#!/usr/bin/env bash
# Builds the armhand binary at two git revisions and compares, byte for byte, every file
# their commands write: `run` on the default scenario and on scenarios/*.toml, `check --json`
# (stdout) and `compare` (files and table) on the same, a small seeded sweep, and two seeded
# `compare --sweep` (CSV and Parquet tables). Exit 0 if all outputs are identical.
#
#   tools/same-bytes.sh REV_A [REV_B]     (REV_B defaults to the working tree's HEAD)
#
# The builds share this checkout's target/ folder (only the workspace crates are rebuilt).
# Timings that a command prints (e.g. wall-clock seconds) are not written to files and are
# not compared; stdout of `run`/`sweep` is therefore not compared, only their files.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
rev_a=$(git -C "$root" rev-parse "${1:?usage: tools/same-bytes.sh REV_A [REV_B]}")
rev_b=$(git -C "$root" rev-parse "${2:-HEAD}")
work=${SAME_BYTES_DIR:-/tmp/same-bytes}
target=${CARGO_TARGET_DIR:-$root/target}
mkdir -p "$work"

build() { # rev -> path of the binary
  local rev=$1 bin=$work/armhand-$1
  if [[ $rev == "$(git -C "$root" rev-parse HEAD)" && -z $(git -C "$root" status --porcelain) ]]; then
    # This checkout is the revision: build it in place (the usual "after" side).
    (cd "$root" && cargo build --release --locked -q -p armhand-cli --target-dir "$target")
    cp "$target/release/armhand" "$bin"
  elif [[ ! -x $bin ]]; then
    local src=$work/src-$rev
    [[ -d $src ]] || git -C "$root" worktree add --detach "$src" "$rev" >/dev/null 2>&1
    (cd "$src" && cargo build --release --locked -q -p armhand-cli --target-dir "$target")
    cp "$target/release/armhand" "$bin"
    git -C "$root" worktree remove --force "$src"
  fi
  echo "$bin"
}

outputs() { # bin out-dir: every command's files under out-dir
  local bin=$1 out=$2
  rm -rf "$out" && mkdir -p "$out"
  local scen=("" "$root"/scenarios/*.toml)
  for s in "${scen[@]}"; do
    local name=default
    [[ -n $s ]] && name=$(basename "$s" .toml)
    # shellcheck disable=SC2086
    "$bin" run -q --out "$out/run-$name" $s
    # check exits 1 when a condition fails; its report is still the output to compare.
    # shellcheck disable=SC2086
    "$bin" check --json $s >"$out/check-$name.json" || echo "exit $?" >>"$out/check-$name.json"
    # compare prints no timing: its table is compared too (the folder named relatively).
    # shellcheck disable=SC2086
    (cd "$out" && "$bin" compare --out "compare-$name" $s >"compare-$name.stdout")
  done
  "$bin" sweep --samples 8 --seed 7 -j 2 --out "$out/sweep" >/dev/null
  (cd "$out" && "$bin" compare --sweep --samples 24 --seed 7 -j 2 --out compare-sweep \
    >compare-sweep.stdout)
  (cd "$out" && "$bin" compare "$root/scenarios/beta3.toml" --sweep --samples 16 --seed 3 \
    --method latin-hypercube --format parquet -j 1 --out compare-sweep-parquet \
    >compare-sweep-parquet.stdout)
}

bin_a=$(build "$rev_a")
bin_b=$(build "$rev_b")
outputs "$bin_a" "$work/out-a"
outputs "$bin_b" "$work/out-b"
if diff -r "$work/out-a" "$work/out-b"; then
  echo "same bytes: $(find "$work/out-a" -type f | wc -l) files identical (${rev_a:0:10} vs ${rev_b:0:10})"
else
  echo "DIFFERENT outputs (${rev_a:0:10} vs ${rev_b:0:10})" >&2
  exit 1
fi
