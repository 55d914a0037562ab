#!/bin/sh
# waits for the main study (pid in $1), then runs the rough-wall extension on one worker
while kill -0 "$1" 2>/dev/null; do sleep 20; done
cd "$(dirname "$0")/../.." || exit 1
rustdrops sweep studies/rough_walls/sweep.toml --out studies/rough_walls/runs --workers 1
rustdrops sweep studies/rough_walls/control.toml --out studies/rough_walls/runs --workers 1
