#!/bin/sh
# waits for the process $1, then recomputes every point's observables with the current
# rustdrops.observables (points analysed by different versions cannot share one hive scan)
while kill -0 "$1" 2>/dev/null; do sleep 10; done
cd "$(dirname "$0")/../.." || exit 1
rustdrops sweep studies/phase_diagram/sweep.toml --out studies/phase_diagram/runs --workers 1 --reanalyse
rustdrops sweep studies/phase_diagram/seeds.toml --out studies/phase_diagram/runs --workers 1
