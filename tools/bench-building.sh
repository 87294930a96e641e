#!/usr/bin/env bash
# Whole-process timing of `lugrefit building`: the default run (one 40 s run
# with one MFD at storey 1 at the default step on the built-in synthetic
# record: process start, making the record, reading the device, the run and
# the uncontrolled reference, the text report), the same on El Centro, and
# the whole `--study thesis`, beside the process start alone: `lugrefit
# --help` and `lugrefit --version` (the shared libraries, Ceres and its
# dependencies among them, loaded by every command).  All are run
# interleaved, N rounds (default 41), so that the load of a shared machine
# falls on all alike; printed: the median wall time with its quartiles, the
# median CPU time (user + system, less sensitive to the load), and the
# difference to `--help` (the run itself, start-up taken out).  El Centro:
# ../shared/datasets/ground-motions/elCentro.AT2 when present (else that
# row is left out; the study then runs on the synthetic record).
# usage: tools/bench-building.sh [LUGREFIT_BIN] [N]
set -eu
BIN=${1:-build/bin/lugrefit}
N=${2:-41}
SRC=$(cd "$(dirname "$0")/.." && pwd)
EC="$SRC/../shared/datasets/ground-motions/elCentro.AT2"
G=""
if [ -r "$EC" ]; then G="--ground $EC"; fi
R=synthetic; [ -n "$G" ] && R=elCentro.AT2
echo "$(grep -m1 "model name" /proc/cpuinfo | sed "s/.*: //"), $(nproc) cores, load $(cut -d" " -f1-3 /proc/loadavg); record: $R"
set -- "$N" "$BIN --help" "$BIN --version" "$BIN building --quiet"
[ -n "$G" ] && set -- "$@" "$BIN building $G --quiet"
set -- "$@" "$BIN building --study thesis $G --quiet"
python3 - "$@" <<'PY'
import os, statistics, subprocess, sys, time
n = int(sys.argv[1]); cmds = [c.split() for c in sys.argv[2:]]
names = ["lugrefit --help (start-up)", "lugrefit --version", "building, default (synthetic, one MFD, 40 s)"]
if len(cmds) == 5:
    names.append("building --ground elCentro.AT2")
names.append("building --study thesis")
wall = [[] for _ in cmds]; cpu = [[] for _ in cmds]
for r in range(n + 2):                     # two warm-up rounds
    for i, c in enumerate(cmds):
        t0 = time.perf_counter()
        p = subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, ru = os.wait4(p.pid, 0)
        t1 = time.perf_counter()
        if status != 0:
            sys.exit(f"{' '.join(c)}: exit status {status}")
        if r >= 2:
            wall[i].append(t1 - t0); cpu[i].append(ru.ru_utime + ru.ru_stime)
base_w, base_c = statistics.median(wall[0]), statistics.median(cpu[0])
for i, name in enumerate(names):
    w = wall[i]; q = statistics.quantiles(w, n=4); mw = statistics.median(w); mc = statistics.median(cpu[i])
    extra = "" if i == 0 else f"; minus --help: {1e3*(mw-base_w):.1f} ms wall, {1e3*(mc-base_c):.1f} ms CPU"
    print(f"{name:46s} wall median {1e3*mw:7.1f} ms (quartiles {1e3*q[0]:.1f} .. {1e3*q[2]:.1f}), CPU {1e3*mc:6.1f} ms{extra}  [{len(w)} runs]")
PY
