#!/usr/bin/env bash
# Batch QA benchmark: a production batch of N synthetic device tests, fitted
# with `lugrefit fit --batch`, timed, and checked: the planted outliers are
# flagged and no other device is.
#
# usage: tools/bench-batch.sh [LUGREFIT] [N] [WORKDIR] [THREADS]
#        (defaults: build/bin/lugrefit, 100, out/bench-batch, 2)
#
# The devices: the 13-kip damper of datasets/friction-13kip.params.json with
# a manufacturing spread (independent normal, relative: Fc and Fs 1.5 %,
# sigma0 8 %, sigma2 4 %, vs 4 %, Fs/Fc kept above 1); each test is the
# thesis's stroke program, 30 s at 200 Hz, 300 N force noise, its force the
# model integrated on the continuous stroke (`lugrefit synth`'s default
# truth: not the fit's own replay).  Planted, at fixed devices:
#   dev-017  worn lining: Fc and Fs 18 % low
#   dev-042  contaminated fluid: sigma2 40 % high
#   dev-063  a stiff rig: sigma0 2.5 times the nominal
#   dev-088  a noisy load cell: 3 times the force noise
# (with fewer devices, those beyond N are not planted).  The generation is
# not timed; the fit --batch run is (wall clock and CPU time, medians of
# REPEATS runs with --restart, default 1: on a shared machine the CPU time
# over the threads is what the load moves least).
set -eu
BIN=${1:-build/bin/lugrefit}
N=${2:-100}
WORK=${3:-out/bench-batch}
THREADS=${4:-2}
REPEATS=${REPEATS:-1}
SRC=$(cd "$(dirname "$0")/.." && pwd)
PARAMS="$SRC/datasets/friction-13kip.params.json"
command -v python3 >/dev/null || { echo "bench-batch: python3 is needed"; exit 1; }
mkdir -p "$WORK/tests" "$WORK/params"

python3 - "$PARAMS" "$WORK/params" "$N" <<'EOF'
import json, random, sys
base, out, n = json.load(open(sys.argv[1])), sys.argv[2], int(sys.argv[3])
rng = random.Random(20240611)
spread = {"Fc": 0.015, "Fs": 0.015, "sigma0": 0.08, "sigma2": 0.04, "vs": 0.04}
planted = {17: {"Fc": 0.82, "Fs": 0.82}, 42: {"sigma2": 1.40}, 63: {"sigma0": 2.5}}
for k in range(1, n + 1):
    p = json.loads(json.dumps(base))
    p.pop("note", None)
    q = p["parameters"]
    for name, s in spread.items():
        q[name]["value"] *= 1.0 + rng.gauss(0.0, s)
    for name, f in planted.get(k, {}).items():
        q[name]["value"] *= f
    if q["Fs"]["value"] < 1.02 * q["Fc"]["value"]:
        q["Fs"]["value"] = 1.02 * q["Fc"]["value"]
    json.dump(p, open("%s/dev-%03d.json" % (out, k), "w"), indent=1)
EOF

t0=$(date +%s.%N)
for k in $(seq 1 "$N"); do
    name=$(printf 'dev-%03d' "$k")
    [ -s "$WORK/tests/$name.csv" ] && continue
    noise=300N
    [ "$k" = 88 ] && noise=900N
    "$BIN" synth --params "$WORK/params/$name.json" --program thesis --duration 30 --rate 200 \
        --noise "$noise" --seed "$k" -o "$WORK/tests/$name.csv" --quiet
done
rm -f "$WORK"/tests/*.truth.json.tmp* 2>/dev/null || true
mkdir -p "$WORK/truth"
mv "$WORK"/tests/*.truth.json "$WORK/truth/" 2>/dev/null || true
t1=$(date +%s.%N)
echo "generated $N tests in $(echo "$t1 - $t0" | bc) s (not timed)"

times=()
cpus=()
for r in $(seq 1 "$REPEATS"); do
    /usr/bin/time -f "%e %U %S" -o "$WORK/time.txt" \
        "$BIN" fit --batch "$WORK/tests" -o "$WORK/fits" --threads "$THREADS" --restart --quiet \
        >"$WORK/summary.txt"
    read -r e u s <"$WORK/time.txt"
    times+=("$e")
    cpus+=("$(echo "$u + $s" | bc)")
done
med() { printf '%s\n' "$@" | sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }'; }
echo "fit --batch of $N tests on $THREADS threads: wall $(med "${times[@]}") s, CPU (user + system) $(med "${cpus[@]}") s (medians of $REPEATS; wall: ${times[*]}; CPU: ${cpus[*]})"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"

python3 - "$WORK/fits/summary.json" "$N" <<'EOF'
import json, sys
d, n = json.load(open(sys.argv[1])), int(sys.argv[2])
planted = {"dev-%03d.csv" % k for k in (17, 42, 63, 88) if k <= n}
flagged = {r["file"] for r in d["rows"] if r["flags"]}
for r in d["rows"]:
    if r["flags"]:
        print("  flagged %s: %s" % (r["file"], r["why"]))
missed, false = planted - flagged, flagged - planted
print("planted %d, flagged %d, missed %d, false flags %d" % (len(planted), len(flagged), len(missed), len(false)))
sys.exit(1 if missed or false else 0)
EOF
