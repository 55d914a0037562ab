#!/bin/sh
# waits for the process $1 (the previous study), then runs the no-wall control on one worker
# (its own directory: its points share the wall runs' layout keys)
while kill -0 "$1" 2>/dev/null; do sleep 20; done
cd "$(dirname "$0")/../.." || exit 1
rustdrops sweep studies/rough_walls/control.toml --out studies/rough_walls/runs_control --workers 1
