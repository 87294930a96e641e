#!/usr/bin/env bash
# Surface benchmark: the residual surfaces of `lugrefit surface`, timed on
# a 12,000-sample synthetic test (the thesis's stroke, 60 s at 200 Hz, 300 N
# noise), medians of REPEATS runs, wall clock and CPU time (user + system).
#   1. the 200 x 200 Fs-vs map (40,000 replays, no parameter shared) on one
#      thread and on two, with this build and, when BASE is given, with a
#      baseline build in the same run (the ratio is what counts on a shared
#      machine), and on one thread with --between linear;
#   2. the full five-parameter scan, 20 points per axis (sigma0, sigma1,
#      sigma2, Fs, vs: 3.2 million grid points), on one thread and on two,
#      and under mpirun -np 2 when there is an MPI module; the threads' own
#      CPU times of the scan on one thread and on two (python3).
# usage: tools/bench-surface.sh [LUGREFIT] [BASE_LUGREFIT] [WORKDIR]
#        (defaults: build/bin/lugrefit, none, out/bench-surface; REPEATS=3)
set -eu
BIN=${1:-build/bin/lugrefit}
BASE=${2:-}
WORK=${3:-out/bench-surface}
REPEATS=${REPEATS:-3}
SRC=$(cd "$(dirname "$0")/.." && pwd)
P="$SRC/datasets/friction-13kip.params.json"
mkdir -p "$WORK"
D="$WORK/t12k.csv"
[ -s "$D" ] || "$BIN" synth --params "$P" --program thesis --duration 59.995 --rate 200 \
    --noise 300N --seed 3 -o "$D" --quiet
N=$(grep -vc '^#' "$D")
N=$((N - 1))

# run LABEL SETS CMD...: REPEATS runs; prints the medians
run() {
    local label=$1 sets=$2
    shift 2
    local w=() c=()
    for _ in $(seq 1 "$REPEATS"); do
        /usr/bin/time -f "%e %U %S" -o "$WORK/time.txt" "$@" >/dev/null 2>&1
        read -r e u s <"$WORK/time.txt"
        w+=("$e")
        c+=("$(echo "$u + $s" | bc)")
    done
    local mw mc
    mw=$(printf '%s\n' "${w[@]}" | sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }')
    mc=$(printf '%s\n' "${c[@]}" | sort -g | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }')
    printf '%-44s wall %8.2f s  cpu %8.2f s  %7.3f wall-ns  %7.3f cpu-ns /sample/set\n' "$label" \
        "$mw" "$mc" "$(echo "$mw * 1000000000 / ($N * $sets)" | bc -l)" \
        "$(echo "$mc * 1000000000 / ($N * $sets)" | bc -l)"
}

echo "$N samples; machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
MAP="--vary Fs=54000:75000:200 --vary vs=1e-3:1e-2:200:log"
for th in 1 2; do
    run "200x200 Fs-vs, this build, $th thread(s)" 40000 \
        env OMP_NUM_THREADS=$th "$BIN" surface "$D" --params "$P" $MAP --quiet
    if [ -n "$BASE" ]; then
        run "200x200 Fs-vs, baseline, $th thread(s)" 40000 \
            env OMP_NUM_THREADS=$th "$BASE" surface "$D" --params "$P" $MAP --quiet
    fi
done
for b in "$BIN" ${BASE:+"$BASE"}; do
    tag="this build"
    [ "$b" = "$BIN" ] || tag="baseline"
    run "200x200 Fs-vs --between linear, $tag, 1 thread" 40000 \
        env OMP_NUM_THREADS=1 "$b" surface "$D" --params "$P" $MAP --between linear --quiet
done
V5="--vary sigma0=5e8:5e9:20:log --vary sigma1=0:1e6:20 --vary sigma2=1e5:2.5e5:20 --vary Fs=54000:75000:20 --vary vs=1e-3:1e-2:20:log"
for th in 1 2; do
    run "20^5 (sigma0 s1 s2 Fs vs), $th thread(s)" 3200000 \
        "$BIN" surface "$D" --params "$P" $V5 --threads $th --quiet
done
# the threads' own CPU times (from /proc, polled while the scan runs), with
# OMP_WAIT_POLICY=passive so that a thread waiting at a barrier sleeps
# rather than spins: on a loaded machine they bound the speed-up that the
# wall clock cannot show (the main thread's time holds the serial part)
if command -v python3 >/dev/null; then
    for th in 1 2; do
        for _ in $(seq 1 "$REPEATS"); do
            OMP_WAIT_POLICY=passive python3 - "$th" "$BIN" surface "$D" --params "$P" $V5 \
                --threads "$th" --quiet <<'PY'
import glob, os, subprocess, sys, time
tck, t0 = os.sysconf("SC_CLK_TCK"), time.time()
p = subprocess.Popen(sys.argv[2:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
last = {}
while p.poll() is None:
    for f in glob.glob("/proc/%d/task/*/stat" % p.pid):
        try:
            a = open(f).read()
        except OSError:
            continue
        a = a[a.rindex(")") + 2:].split()
        last[f.split("/")[4]] = (int(a[11]) + int(a[12])) / tck
    time.sleep(0.05)
th = sorted(last.values(), reverse=True)
print("20^5, %s thread(s), passive wait: wall %6.2f s, threads' CPU %s s"
      % (sys.argv[1], time.time() - t0, " + ".join("%.2f" % x for x in th)))
PY
        done
    done
fi
MPIRUN=$(command -v mpirun || true)
if [ -n "$MPIRUN" ] && [ -f "$(dirname "$BIN")/../lib/lugrefit_mpi.so" ]; then
    ROOT=""
    [ "$(id -u)" = 0 ] && ROOT="--allow-run-as-root"
    run "20^5, mpirun -np 2, 1 thread each" 3200000 \
        "$MPIRUN" $ROOT --oversubscribe -np 2 "$BIN" surface "$D" --params "$P" $V5 --threads 1 --quiet
fi
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
