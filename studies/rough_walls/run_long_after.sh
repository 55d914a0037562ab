#!/bin/sh
# waits for the process $1 (the previous study), then runs the long wall runs on one worker
while kill -0 "$1" 2>/dev/null; do sleep 20; done
cd "$(dirname "$0")/../.." || exit 1
rustdrops sweep studies/rough_walls/long.toml --out studies/rough_walls/runs_long --workers 1
