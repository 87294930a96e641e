#!/usr/bin/env bash
# Benchmark of an extended-model fit on real data: `lugrefit fit` of
# lugre+backlash+asymmetry jointly on the six sine tests of the BRFD
# friction damper (../shared/datasets/real/brfd-friction-damper, 68,102
# samples), whole process, no start file.  With a second binary (a
# baseline build) both run alternately in the same session, so that the
# machine's load falls on both alike; prints every run's wall and CPU
# seconds, the medians, their ratio, and the rms of each fit.
# usage: tools/bench-brfd-joint.sh LUGREFIT_BIN [BASELINE_BIN] [N] [DATA_DIR]
set -eu
BIN=${1:?usage: bench-brfd-joint.sh LUGREFIT_BIN [BASELINE_BIN] [N] [DATA_DIR]}
BASE=${2:-}
N=${3:-3}
HERE=$(cd "$(dirname "$0")/.." && pwd)
DATA=${4:-$HERE/../shared/datasets/real/brfd-friction-damper}
[ -d "$DATA" ] || { echo "no data folder $DATA" >&2; exit 66; }
FILES=$(ls "$DATA"/dataset-3_*Hz30lbtension*amplitude.csv)
[ "$(echo "$FILES" | wc -l)" = 6 ] || { echo "expected the six sine tests in $DATA" >&2; exit 66; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT

# one run: wall and CPU seconds, and the fit's rms [N]
run() { # BIN TAG K
    local t
    /usr/bin/time -o "$W/$2.$3.time" -f "%e %U %S" "$1" fit $FILES \
        --model lugre+backlash+asymmetry --json >"$W/$2.$3.json" 2>"$W/$2.$3.err"
    t=$(tail -1 "$W/$2.$3.time")
    set -- "$1" "$2" "$3" $t
    local rms
    rms=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['fit']['rms'])" \
          "$W/$2.$3.json")
    awk -v tag="$2" -v k="$3" -v w="$4" -v u="$5" -v s="$6" -v r="$rms" \
        'BEGIN {printf "%-8s run %d: wall %8.2f s  cpu %8.2f s  rms %.6f N\n", tag, k, w, u + s, r}'
    echo "$2 $4 $(awk -v u="$5" -v s="$6" 'BEGIN {print u + s}') $rms" >>"$W/runs"
}
for k in $(seq "$N"); do
    run "$BIN" new "$k"
    [ -n "$BASE" ] && run "$BASE" base "$k"
done
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
for tag in new base; do
    grep -q "^$tag " "$W/runs" || continue
    w=$(awk -v t=$tag '$1 == t {print $2}' "$W/runs" | median)
    c=$(awk -v t=$tag '$1 == t {print $3}' "$W/runs" | median)
    r=$(awk -v t=$tag '$1 == t {print $4}' "$W/runs" | median)
    printf '%-8s median of %d: wall %.2f s, cpu %.2f s, rms %.6f N\n' "$tag" "$N" "$w" "$c" "$r"
    eval "W_$tag=$w C_$tag=$c R_$tag=$r"
done
if [ -n "$BASE" ]; then
    awk -v wn="$W_new" -v wb="$W_base" -v cn="$C_new" -v cb="$C_base" -v rn="$R_new" -v rb="$R_base" \
        'BEGIN {printf "speed-up: wall %.1fx, cpu %.1fx; rms %+.4f %% of the baseline'"'"'s\n",
                wb / wn, cb / cn, 100 * (rn - rb) / rb}'
fi
