#!/usr/bin/env bash
# Builds the armhand binary at two git revisions and compares, byte for byte, every file
# their commands write: `run` on the default scenario and on scenarios/*.toml, `check --json`
# (stdout) and `compare` (files and table) on the same, `scenario` (stdout), `compare --sweep`
# (CSV and Parquet tables), `synth` and `identify`, a small `tune`, two small seeded sweeps
# (one across the paper's ±50 % arm box, so with non-physical samples skipped), and the
# message and exit code of every bad input in tools/same-bytes-errors.txt. Exit 0 if all
# outputs are identical.
#
#   tools/same-bytes.sh REV_A [REV_B]     (REV_B defaults to the working tree's HEAD)
#
# The working tree's HEAD, when it is clean, is built in place in this checkout's target
# folder ($CARGO_TARGET_DIR, else target/). Any other revision is checked out in a worktree
# under $SAME_BYTES_DIR and built in a target folder of its own
# ($SAME_BYTES_DIR/target-worktree, kept between runs so only the workspace crates are
# rebuilt), never in the checkout's: cargo judges a path crate fresh by its files' times, and
# a worktree's freshly checked-out files built into the shared folder could leave the
# checkout's own binary judged fresh when it is not, so that one binary was compared with
# itself.
# Timings that a command prints (e.g. wall-clock seconds) are not written to files and are
# not compared; stdout of `run`/`sweep` is therefore not compared, only their files.
set -euo pipefail
root=$(git rev-parse --show-toplevel)
rev_a=$(git -C "$root" rev-parse "${1:?usage: tools/same-bytes.sh REV_A [REV_B] (a revision other than a clean HEAD is built in a worktree, in the target folder \$SAME_BYTES_DIR/target-worktree of its own)}")
rev_b=$(git -C "$root" rev-parse "${2:-HEAD}")
work=${SAME_BYTES_DIR:-/tmp/same-bytes}
target=${CARGO_TARGET_DIR:-$root/target}
# The worktrees' own target folder: never the checkout's.
worktree_target=$work/target-worktree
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
    (cd "$src" && cargo build --release --locked -q -p armhand-cli --target-dir "$worktree_target")
    cp "$worktree_target/release/armhand" "$bin"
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
  "$bin" sweep --samples 24 --seed 3 -j 2 --out "$out/sweep-gains" \
    "$root/scenarios/sweep/gains.toml" >/dev/null
  "$bin" scenario >"$out/scenario.toml"
  "$bin" compare -q --out "$out/compare"
  "$bin" compare -q --sweep --samples 6 --seed 4 -j 2 --out "$out/compare-sweep"
  # identify on synthetic data, and a small tune (a short horizon, few evaluations).
  # (The input files sit in one folder for both binaries: the outputs name their path.)
  "$bin" synth -q --sweeps 4 --seed 2 --out "$work/data.csv"
  cp "$work/data.csv" "$out/data.csv"
  "$bin" identify -q --out "$out/identify" "$work/data.csv"
  sed -e 's/^evaluations = 400/evaluations = 6/' -e 's/^samples = 256/samples = 4/' \
    -e 's/^particles = 20/particles = 3/' -e 's/^validation_samples = 1024/validation_samples = 4/' \
    -e 's/^method = "rk4"/method = "rk4"\nhorizon = 0.5\nsettle_time = 0.25/' \
    "$root/scenarios/tune-paper.toml" >"$work/tune-small.toml"
  "$bin" tune -q --threads 2 --out "$out/tune" "$work/tune-small.toml"
  # Bad input: one scenario per line (TOML with \n for line breaks); stderr and exit code.
  # The files sit in one folder for both binaries, so the messages name the same path.
  local bad=$work/bad i=0
  mkdir -p "$bad"
  while IFS= read -r line; do
    [[ -z $line || $line == \#* ]] && continue
    i=$((i + 1))
    printf '%b' "$line" >"$bad/bad-$i.toml"
    for cmd in run "sweep --samples 4"; do
      local rc=0 log=$out/bad-$i-${cmd%% *}.err
      # shellcheck disable=SC2086
      "$bin" $cmd -q --out "$out/bad-out" "$bad/bad-$i.toml" >/dev/null 2>"$log" || rc=$?
      echo "exit $rc" >>"$log"
    done
    rm -rf "$out/bad-out"
  done <"$root/tools/same-bytes-errors.txt"
  (cd "$out" && "$bin" compare --sweep --samples 24 --seed 7 -j 2 --out compare-sweep \
    >compare-sweep.stdout)
  (cd "$out" && "$bin" compare "$root/scenarios/beta3.toml" --sweep --samples 16 --seed 3 \
    --method latin-hypercube --format parquet -j 1 --out compare-sweep-parquet \
    >compare-sweep-parquet.stdout)
}

bin_a=$(build "$rev_a")
bin_b=$(build "$rev_b")
if [[ $rev_a != "$rev_b" ]] && cmp -s "$bin_a" "$bin_b"; then
  echo "note: the binaries of ${rev_a:0:10} and ${rev_b:0:10} are identical (the revisions differ in no compiled code?)" >&2
fi
outputs "$bin_a" "$work/out-a"
outputs "$bin_b" "$work/out-b"
if diff -r "$work/out-a" "$work/out-b"; then
  echo "same bytes: $(find "$work/out-a" -type f | wc -l) files identical (${rev_a:0:10} vs ${rev_b:0:10})"
else
  echo "DIFFERENT outputs (${rev_a:0:10} vs ${rev_b:0:10})" >&2
  exit 1
fi
