#!/bin/sh
# waits for the process $1 (the previous study), then runs the second seed on one worker
while kill -0 "$1" 2>/dev/null; do sleep 20; done
cd "$(dirname "$0")/../.." || exit 1
rustdrops sweep studies/phase_diagram/seeds.toml --out studies/phase_diagram/runs --workers 1
