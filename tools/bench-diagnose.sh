#!/usr/bin/env bash
# Whole-process timing of `lugrefit diagnose` on a synthetic 12,000-sample
# test (60 s at 200 Hz, the thesis's 13-kip device with a thermal fade,
# 266 N of force noise), diagnosed at the base model's fit: process start,
# CSV read, the diagnosis of all twelve catalogue effects, output.  With a
# second binary (a baseline build) both run alternately in the same
# session; prints the medians and quartiles of N runs each, their ratio,
# and whether the two diagnoses name the same effect first (wall seconds and
# CPU seconds, user + system, the latter less sensitive to the load).
# usage: tools/bench-diagnose.sh LUGREFIT_BIN [BASELINE_BIN] [N]
set -eu
BIN=${1:?usage: bench-diagnose.sh LUGREFIT_BIN [BASELINE_BIN] [N]}
BASE=${2:-}
N=${3:-11}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cat >"$W/p.json" <<'J'
{"format": "lugrefit-params/1", "model": "lugre+thermal",
 "parameters": {"sigma0": {"value": 1.5762e9}, "sigma1": {"value": 2.0e5},
  "sigma2": {"value": 1.7513e5}, "Fc": {"value": 53240}, "Fs": {"value": 62275},
  "vs": {"value": 0.003048}, "fade": {"value": 3e-6}, "tau": {"value": 60}}}
J
"$BIN" synth --params "$W/p.json" --model lugre+thermal --duration 59.995 --rate 200 \
    --noise 266N --seed 5 -o "$W/t.csv" 2>/dev/null
"$BIN" fit "$W/t.csv" -o "$W/fit0.json" --quiet >/dev/null 2>&1
one() { # BIN TAG: wall seconds to TAG.times, CPU (user + system) to TAG.cpu
    /usr/bin/time -o "$W/$2.t" -f "%e %U %S" \
        "$1" diagnose "$W/t.csv" --params "$W/fit0.json" --json >"$W/$2.json" 2>/dev/null
    awk '{print $1}' "$W/$2.t" >>"$W/$2.times"
    awk '{print $2 + $3}' "$W/$2.t" >>"$W/$2.cpu"
}
for _ in $(seq "$N"); do
    one "$BIN" new
    [ -n "$BASE" ] && one "$BASE" base
done
stats() { sort -g "$1" | awk '{a[NR]=$1} END {printf "%.4f %.4f %.4f", a[int((NR+1)/2)], a[int((NR+3)/4)], a[int((3*NR+1)/4)]}'; }
first() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d['candidates'][0]['effect'] if d['candidates'] else '-')" "$1"; }
for tag in new base; do
    [ -f "$W/$tag.times" ] || continue
    set -- $(stats "$W/$tag.times") $(stats "$W/$tag.cpu")
    printf '%-5s diagnose (whole process): wall median %s s (quartiles %s .. %s), cpu median %s s (%s .. %s), %d runs; first: %s\n' \
        "$tag" "$1" "$2" "$3" "$4" "$5" "$6" "$N" "$(first "$W/$tag.json")"
    eval "M_$tag=$1 C_$tag=$4"
done
if [ -n "$BASE" ]; then
    awk -v n="$M_new" -v b="$M_base" -v cn="$C_new" -v cb="$C_base" \
        'BEGIN {printf "ratio baseline/new: wall %.2f, cpu %.2f\n", b / n, cb / cn}'
fi
