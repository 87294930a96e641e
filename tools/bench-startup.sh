#!/usr/bin/env bash
# Whole-process start-up: `lugrefit --help`, `lugrefit replay` and
# `lugrefit fit` (a synthetic 12,000-sample test made by `lugrefit synth`, no
# start file), for this build and a baseline build, in the same interleaved
# rounds so that the load of a shared machine falls on both alike; and
# /bin/true, the floor of a process start through this harness.  Printed per
# command: the median wall time with its quartiles and the median CPU time
# (user + system) of N runs (default 21, after two warm-up rounds), the
# ratios baseline / this build, the fit's own part (lf_fit's time as
# `fit --json` reports it, N more runs), and how many shared objects the process
# mapped (LD_DEBUG=files: the executable's dependencies and what it loaded
# later).  Then the dynamic loader's own statistics for `--help`
# (LD_DEBUG=statistics: relocations, and the time it spent).  With
# --instructions, also the instructions each command executes (valgrind's
# callgrind, one run each, OMP_NUM_THREADS=1): a count the load of a shared
# machine does not change, for comparing builds when the clock cannot.
#
# usage: tools/bench-startup.sh [-n N] [--instructions] [--base BIN | --base-rev REV] [BIN]
#   BIN            the build to measure (default build/bin/lugrefit)
#   --base BIN     the baseline program
#   --base-rev REV build the baseline from git revision REV (e.g. the branch
#                  point) in build-base/ (Release, no tests) and use it
set -eu
SRC=$(cd "$(dirname "$0")/.." && pwd)
N=21 BASE="" REV="" BIN="" IR=0
while [ $# -gt 0 ]; do
  case $1 in
    -n) N=$2; shift 2 ;;
    --instructions) IR=1; shift ;;
    --base) BASE=$2; shift 2 ;;
    --base-rev) REV=$2; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) BIN=$1; shift ;;
  esac
done
BIN=${BIN:-$SRC/build/bin/lugrefit}
[ -x "$BIN" ] || { echo "bench-startup: $BIN: no such program (build first)" >&2; exit 66; }
if [ -n "$REV" ]; then
  commit=$(git -C "$SRC" rev-parse --verify "$REV^{commit}")
  BD="$SRC/build-base"
  if [ "$(cat "$BD/commit" 2>/dev/null)" != "$commit" ] || [ ! -x "$BD/build/bin/lugrefit" ]; then
    echo "building the baseline $REV ($commit) in build-base/ ..." >&2
    rm -rf "$BD" && mkdir -p "$BD/src"
    git -C "$SRC" archive "$commit" | tar -x -C "$BD/src"
    cmake -S "$BD/src" -B "$BD/build" -DCMAKE_BUILD_TYPE=Release -DLUGREFIT_TESTS=OFF > "$BD/log" 2>&1
    cmake --build "$BD/build" -j2 >> "$BD/log" 2>&1 || { echo "bench-startup: the baseline build failed (build-base/log)" >&2; exit 70; }
    echo "$commit" > "$BD/commit"
  fi
  BASE="$BD/build/bin/lugrefit"
fi

W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
. "$SRC/tools/bench-test-data.sh"
echo "$(grep -m1 "model name" /proc/cpuinfo | sed "s/.*: //"), $(nproc) cores, load $(cut -d" " -f1-3 /proc/loadavg); $N runs each"
echo "this build: $BIN"
[ -n "$BASE" ] && echo "baseline:   $BASE"
cd "$W"
python3 - "$N" "$BIN" "$BASE" "$T" "$P" "$IR" <<'PY'
import json, os, re, shutil, statistics, subprocess, sys, time
n, new, base, csv, par, ir = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6] == "1"
tests = [("--help", ["--help"]), ("replay", ["replay", csv, "--params", par, "--quiet"]),
         ("fit", ["fit", csv, "--quiet"])]
builds = [("base", base), ("new", new)] if base else [("new", new)]
runs = [("true", "/bin/true", [])] + [(b, p, t) for _, t in tests for b, p in builds]
wall = {}; cpu = {}

def once(prog, args, env=None):
    t0 = time.perf_counter()
    p = subprocess.Popen([prog] + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    _, status, ru = os.wait4(p.pid, 0)
    t1 = time.perf_counter()
    if status != 0:
        sys.exit(f"bench-startup: {prog} {' '.join(args)}: exit status {status >> 8}")
    return t1 - t0, ru.ru_utime + ru.ru_stime

for r in range(n + 2):                      # two warm-up rounds
    for b, prog, args in runs:
        w, c = once(prog, args)
        if r >= 2:
            wall.setdefault((prog, tuple(args)), []).append(w)
            cpu.setdefault((prog, tuple(args)), []).append(c)

def objects(prog, args):
    """Shared objects the process mapped (LD_DEBUG=files), the program excluded."""
    env = dict(os.environ, LD_DEBUG="files")
    p = subprocess.run([prog] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
    return len(set(re.findall(r"file=(\S+) \[0\];  (?:needed|dynamically loaded)", p.stderr)))

def fmt(k):
    w, c = wall[k], cpu[k]; q = statistics.quantiles(w, n=4)
    return statistics.median(w), statistics.median(c), q
print(f"\n{'command':8s} {'build':5s} {'wall median':>12s} {'(quartiles)':>20s} {'CPU median':>11s} {'objects':>8s}")
mw, mc, q = fmt(("/bin/true", ()))
print(f"{'true':8s} {'':5s} {1e3*mw:9.2f} ms {f'({1e3*q[0]:.2f} .. {1e3*q[2]:.2f})':>20s} {1e3*mc:8.2f} ms")
res = {}
for name, t in tests:
    for b, prog in builds:
        k = (prog, tuple(t)); mw, mc, q = fmt(k); res[(name, b)] = (mw, mc)
        print(f"{name:8s} {b:5s} {1e3*mw:9.2f} ms {f'({1e3*q[0]:.2f} .. {1e3*q[2]:.2f})':>20s} {1e3*mc:8.2f} ms {objects(prog, t):8d}")
if base:
    print("\nratios base / new (wall, CPU):")
    for name, _ in tests:
        bw, bc = res[(name, "base")]; nw, nc = res[(name, "new")]
        print(f"  {name:8s} {bw / nw:5.2f}x wall  {bc / nc:5.2f}x CPU   ({1e3*(bw-nw):+.2f} ms wall saved)")
# the fit's own part: lf_fit's seconds as the program reports them (--json)
inproc = {}
for r in range(n):
    for b, prog in builds:
        out = subprocess.run([prog, "fit", csv, "--json", "--quiet"], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, text=True).stdout
        inproc.setdefault(b, []).append(json.loads(out)["fit"]["seconds"])
print("\nof which the fit itself (lf_fit, in process; fit --json's fit.seconds, median):")
for b, _ in builds:
    print(f"  {b:5s} {1e3*statistics.median(inproc[b]):8.2f} ms; the rest (start-up, reading, output): "
          f"{1e3*(res[('fit', b)][0] - statistics.median(inproc[b])):.2f} ms")
print("\ntargets (issue 12, whole process, median wall):")
for name, lim in (("--help", 3e-3), ("fit", 20e-3)):
    v = res[(name, "new")][0]
    print(f"  {name:8s} {1e3*v:6.2f} ms  (<= {1e3*lim:.0f} ms: {'met' if v <= lim else 'NOT met'})")

def stats(prog):
    env = dict(os.environ, LD_DEBUG="statistics")
    p = subprocess.run([prog, "--help"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
    g = lambda pat: (re.search(pat, p.stderr) or [None, "?"])[1]
    return g(r"total startup time in dynamic loader:\s+(\d+)"), g(r"final number of relocations:\s+(\d+)"), \
           g(r"number of relative relocations:\s+(\d+)")
print("\ndynamic loader, --help (LD_DEBUG=statistics; one run, cycles are noisy):")
for b, prog in builds:
    c, rel, relr = stats(prog)
    print(f"  {b:5s} startup {c:>10s} cycles, {rel} relocations ({relr} relative)")

if ir:
    if not shutil.which("valgrind"):
        sys.exit("bench-startup: --instructions needs valgrind")
    def instructions(prog, args):
        env = dict(os.environ, OMP_NUM_THREADS="1")
        p = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", prog] + args,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
        m = re.search(r"Collected : (\d+)", p.stderr)
        return int(m.group(1)) if m else float("nan")
    print("\ninstructions executed (callgrind, one run each, OMP_NUM_THREADS=1):")
    print(f"  {'true':8s} {instructions('/bin/true', []) / 1e6:10.2f} M")
    for name, t in tests:
        v = {b: instructions(prog, t) for b, prog in builds}
        line = "  ".join(f"{b} {v[b] / 1e6:9.2f} M" for b, _ in builds)
        ratio = f"  ({v['base'] / v['new']:.2f}x)" if base else ""
        print(f"  {name:8s} {line}{ratio}")
PY
