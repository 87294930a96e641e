#!/usr/bin/env bash
# The folder include graph of lib/: every folder is a floor of the house,
# and a file may include only headers of its own floor or of a floor
# below (a public header lugrefit/X.h counts as the folder that implements
# it, a private header FOLDER/X.h as FOLDER).  Prints every include that
# goes up, every folder that is not on the list, and exits 1 on either;
# exits 0 with the graph's edges when the house stands.
# usage: tools/check-layers.sh [SOURCE_DIR]
set -u
SRC=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$SRC/lib" || exit 2

# The floors, lowest first (the pipeline's order: the data, the model, its
# replay, the objective, the solvers, the diagnosis, what is built on them).
FLOORS="core model io replay objective fit diagnose synth device building report batch bench"

# public header -> the folder that implements it
owner() {
    case $1 in
    status.h | history.h | api.h | modules.h | threads.h) echo core ;;
    model.h | effect.h) echo model ;;
    units.h | csv.h | params.h | atomic.h) echo io ;;
    replay.h) echo replay ;;
    objective.h) echo objective ;;
    fit.h | scan.h) echo fit ;;
    diagnose.h) echo diagnose ;;
    synth.h) echo synth ;;
    device.h | export.h) echo device ;;
    building.h | ground.h) echo building ;;
    report.h) echo report ;;
    batch.h) echo batch ;;
    bench.h) echo bench ;;
    *) echo "?" ;;
    esac
}
floor_of() {
    local k=0 f
    for f in $FLOORS; do
        [ "$f" = "$1" ] && { echo $k; return; }
        k=$((k + 1))
    done
    echo -1
}

bad=0
for d in */; do
    d=${d%/}
    [ "$d" = include ] && continue
    if [ "$(floor_of "$d")" -lt 0 ]; then
        echo "lib/$d: a folder that is not on the list of floors (tools/check-layers.sh)"
        bad=1
    fi
done
for h in include/lugrefit/*.h; do
    b=$(basename "$h")
    if [ "$(owner "$b")" = "?" ]; then
        echo "lib/$h: a public header with no owning folder (tools/check-layers.sh)"
        bad=1
    fi
done

edges=$(mktemp)
trap 'rm -f "$edges"' EXIT
while IFS= read -r line; do
    file=${line%%:*}
    inc=${line#*:}
    inc=${inc#*\"}
    inc=${inc%%\"*}
    from=${file%%/*}
    [ "$from" = include ] && continue
    case $inc in
    lugrefit/*) to=$(owner "${inc#lugrefit/}") ;;
    */*) to=${inc%%/*} ;;
    *) continue ;;
    esac
    [ "$to" = "$from" ] && continue
    ff=$(floor_of "$from")
    ft=$(floor_of "$to")
    echo "$from -> $to" >>"$edges"
    if [ "$ft" -lt 0 ] || [ "$ft" -gt "$ff" ]; then
        echo "lib/$file includes \"$inc\" ($to, above $from)"
        bad=1
    fi
done < <(grep -rHo '^#include "[^"]*"' --include='*.c' --include='*.h' --include='*.cc' . |
         sed 's|^\./||')
if [ $bad = 0 ]; then
    echo "lib/ include graph: no include goes up ($(sort -u "$edges" | wc -l) folder edges, floors $FLOORS)"
    sort -u "$edges" | sed 's/^/  /'
fi
exit $bad
