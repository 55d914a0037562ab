# Shared by the yielding study's stage scripts (sourced, from the repository root):
#   lane NAME FILE...   runs each studies/yielding/FILE.toml with its own command's --out
#                       (the line at the top of the file), one worker, one after another,
#                       appending to studies/yielding/logs/NAME.log; a failed file does not
#                       stop the lane (finished points are skipped on a rerun).
#   out_of FILE         that --out
RD=${RUSTDROPS:-rustdrops}
out_of() {
    sed -n 's/^#   rustdrops sweep .* --out \([^ ]*\) .*/\1/p' "studies/yielding/$1.toml"
}
lane() {
    local name=$1 f out
    shift
    for f in "$@"; do
        out=$(out_of "$f")
        echo "## $(date -u +%FT%TZ) $f -> $out"
        "$RD" sweep "studies/yielding/$f.toml" --out "$out" --workers 1 || echo "## $f: exit $?"
    done >> "studies/yielding/logs/$name.log" 2>&1
}
