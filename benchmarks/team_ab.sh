#!/usr/bin/env bash
# A/B of the multi-threaded step: the stepping harness (examples/prof.rs) built against the
# engine before the worker team (commit 8e082b9, rayon fork-join per phase) and against this
# tree, interleaved, 3 rounds, L = 128 / 256 / 512 on 1 and 2 threads.
#
#   benchmarks/team_ab.sh > benchmarks/results/team_ab.txt
set -euo pipefail
root=$(git rev-parse --show-toplevel)
old=/tmp/rustdrops-old-engine
[ -d "$old" ] || git -C "$root" worktree add -f "$old" 8e082b9 >&2
mkdir -p "$old/crates/rustdrops-core/examples"
cp "$root/crates/rustdrops-core/examples/prof.rs" "$old/crates/rustdrops-core/examples/"
(cd "$old" && CARGO_TARGET_DIR=/tmp/rustdrops-old-target cargo build -q --release -p rustdrops-core --example prof)
(cd "$root" && cargo build -q --release -p rustdrops-core --example prof)
A=/tmp/rustdrops-old-target/release/examples/prof
B="$root/target/release/examples/prof"
for L in 128 256 512; do
  S=$((20000 * 128 * 128 / (L * L)))
  for _ in 1 2 3; do
    for bin in "$A" "$B"; do
      for t in 1 2; do
        echo "$([ "$bin" = "$A" ] && echo old || echo team) $("$bin" "$L" "$t" "$S")"
      done
    done
  done
done
