#!/usr/bin/env bash
# End-to-end checks of `lugrefit surface` on grids of three to five axes:
# the projections and the minima of the whole grid, the N-D CSV and JSON,
# the same bits on one thread and two, the checkpoint (a real Ctrl-C in the
# middle of a scan, then a resumed run whose outputs equal an uninterrupted
# one's), and the grid split across two MPI ranks (mpirun -np 2).
# usage: bash surface_nd.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u

BIN=${1:?usage: surface_nd.sh LUGREFIT_BIN SRC_DIR WORK_DIR}
SRC=${2:?}
WORK=${3:?}
mkdir -p "$WORK" || exit 1
WORK=$(cd "$WORK" && pwd)/run
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' >"$WORK/lsan.supp"
export LSAN_OPTIONS="suppressions=$WORK/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

. "$SRC/tests/support/clitest.sh"
cd "$WORK" || exit 1

# a 30 s synthetic test whose truth is known (the thesis's stroke, 300 N noise)
PARAMS="$SRC/datasets/friction-13kip.params.json"
"$BIN" synth --params "$PARAMS" --program thesis --duration 30 --rate 200 --noise 300N \
    --seed 11 -o d.csv --quiet || exit 1

V3="--vary Fs=58000:66000:9 --vary vs=2e-3:5e-3:7:log --vary sigma0=1e9:2.5e9:5:log"
expect_exit 0 "a 3-D scan" "$BIN" surface d.csv --params "$PARAMS" $V3 --quiet
cp out.txt s3.txt
check "it says what a projection is" grep -q "3-D grid of 315 points; each view below is a projection" s3.txt
check "the map of every pair of axes" test "$(grep -c '^-- .* and .*, minimum over' s3.txt)" -eq 3
check "the curve of every axis" test "$(grep -c '^-- [A-Za-z0-9]*, minimum over' s3.txt)" -eq 3
check "the minima of the whole grid, with every axis" grep -q "rank *Fs *vs *sigma0" s3.txt
check "the truth's neighbourhood is the best minimum" \
    awk '/^ +1 / { if ($2 >= 61000 && $2 <= 63000 && $3 > 2.5e-3 && $3 < 3.6e-3) ok = 1 } END { exit !ok }' s3.txt
check "80 columns" awk 'length($0) > 80 { exit 1 }' s3.txt

expect_exit 0 "a 4-D scan to CSV, JSON and PNG" "$BIN" surface d.csv --params "$PARAMS" $V3 \
    --vary sigma2=1.5e5:2e5:4 -o s4.csv --plot s4.png --json --quiet
mv out.txt s4.json
check "CSV: a column per axis" test "$(head -n 1 s4.csv)" = "Fs [N],vs [m/s],sigma0 [N/m],sigma2 [N.s/m],ssr [N^2]"
check "CSV: a row per grid point" test "$(wc -l <s4.csv)" -eq $((9 * 7 * 5 * 4 + 1))
check "PNG (the corner plot)" is_png s4.png
if command -v python3 >/dev/null 2>&1; then
    check "JSON: nested ssr, axes, minima with every axis, projections" python3 -c '
import json, sys
d = json.load(open("s4.json"))
g = d["grid"]
assert g["dims"] == 4 and [a["name"] for a in g["axes"]] == ["Fs", "vs", "sigma0", "sigma2"]
s = d["ssr"]
assert len(s) == 9 and len(s[0]) == 7 and len(s[0][0]) == 5 and len(s[0][0][0]) == 4
m = d["minima"]
assert m and all(set(["Fs", "vs", "sigma0", "sigma2", "ssr", "index"]) <= set(x) for x in m)
assert [x["ssr"] for x in m] == sorted(x["ssr"] for x in m)
i = m[0]["index"]
assert s[i[0]][i[1]][i[2]][i[3]] == m[0]["ssr"]
# no neighbour of a minimum is lower (the 80-cell neighbourhood)
import itertools
for x in m:
    a = x["index"]
    for o in itertools.product((-1, 0, 1), repeat=4):
        b = [a[k] + o[k] for k in range(4)]
        if any(b[k] < 0 or b[k] >= len(g["axes"][k]["values"]) for k in range(4)):
            continue
        v = s[b[0]][b[1]][b[2]][b[3]]
        assert v is None or v >= x["ssr"]
p = d["projections"]
assert len(p) == 4 + 6
one = [q for q in p if q["axes"] == ["vs"]][0]["ssr"]
assert min(one) == m[0]["ssr"]
pair = [q for q in p if q["axes"] == ["Fs", "sigma2"]][0]["ssr"]
assert pair[i[0]][i[3]] == m[0]["ssr"]
# every projection value is the minimum over the hidden axes
for a in range(9):
    for b in range(4):
        assert pair[a][b] == min(s[a][j][k][b] for j in range(7) for k in range(5))
'
fi
# the CSV and a replay agree on a grid point, to the last digit (every
# point is what replay computes for that set)
check "a grid point is the replay's SSR" python3 -c '
import csv, json, subprocess, sys
rows = list(csv.reader(open("s4.csv")))
r = rows[1 + 123]
p = json.load(open(sys.argv[2]))
for k, name in zip(range(4), ["Fs", "vs", "sigma0", "sigma2"]):
    p["parameters"][name]["value"] = float(r[k])
json.dump(p, open("pt.json", "w"))
out = subprocess.run([sys.argv[1], "replay", "d.csv", "--params", "pt.json", "--json", "--quiet"],
                     capture_output=True, text=True).stdout
assert abs(json.loads(out)["ssr"] - float(r[4])) <= 1e-9 * float(r[4]), (out, r)
' "$BIN" "$PARAMS"

# threads: the same bits
V5="--vary sigma0=1e9:2.5e9:6:log --vary sigma1=0:5e5:5 --vary sigma2=1.5e5:2e5:5 --vary Fs=58000:66000:6 --vary vs=2e-3:5e-3:5:log"
expect_exit 0 "5-D on one thread" "$BIN" surface d.csv --params "$PARAMS" $V5 --threads 1 -o t1.csv --json --quiet
mv out.txt t1.json
expect_exit 0 "5-D on two threads" "$BIN" surface d.csv --params "$PARAMS" $V5 --threads 2 -o t2.csv --json --quiet
mv out.txt t2.json
check "one thread and two: the same CSV, bit for bit" cmp -s t1.csv t2.csv
check "... and the same JSON but for the time" \
    cmp -s <(sed 's/"seconds": [^,]*,//' t1.json) <(sed 's/"seconds": [^,]*,//' t2.json)
expect_exit 64 "--threads 0 is refused" "$BIN" surface d.csv --params "$PARAMS" $V3 --threads 0
check "... saying what it wants" grep -q "whole number of threads" err.txt

# the checkpoint: interrupt a scan in the middle (Ctrl-C), resume it
VBIG="--vary sigma0=8e8:3e9:16:log --vary Fs=56000:68000:14 --vary vs=1.5e-3:6e-3:14:log --vary Fc=50000:56000:10"
"$BIN" surface d.csv --params "$PARAMS" $VBIG --threads 1 -o big.csv --quiet >/dev/null 2>int.err &
pid=$!
for _ in $(seq 1 600); do # wait for some grid points in the checkpoint (header + data)
    if [ -f big.csv.partial ] && [ "$(stat -c %s big.csv.partial)" -gt 40000 ]; then break; fi
    if ! kill -0 $pid 2>/dev/null; then break; fi
    sleep 0.05
done
kill -INT $pid 2>/dev/null
wait $pid
st=$?
check "Ctrl-C stops the scan with 130" test "$st" -eq 130
check "... saying where the points are kept" grep -q "kept in big.csv.partial: run the same command again to resume" int.err
check "... no CSV yet, nothing temporary" sh -c '! test -e big.csv && ! ls | grep -q "\.tmp"'
check "the checkpoint is there" test -s big.csv.partial
expect_exit 0 "the same command resumes" "$BIN" surface d.csv --params "$PARAMS" $VBIG -o big.csv
check "... saying so" grep -q "resuming from big.csv.partial: [0-9]* of 31360 grid points already done" err.txt
cp out.txt resumed.txt
check "... and removes the checkpoint once done" test ! -e big.csv.partial
expect_exit 0 "an uninterrupted run" "$BIN" surface d.csv --params "$PARAMS" $VBIG -o whole.csv --quiet
check "the resumed CSV is the uninterrupted one, bit for bit" cmp -s big.csv whole.csv
check "... and so is what it prints" cmp -s resumed.txt out.txt
printf 'lugrefit-surface-checkpoint/1\nscan 00\npoints 3\n\n' >other.partial
expect_exit 64 "a checkpoint of another scan is refused" "$BIN" surface d.csv --params "$PARAMS" $V3 \
    --checkpoint other.partial
check "... saying what to do" grep -q "another scan.*--restart" err.txt
expect_exit 0 "--restart starts afresh over it" "$BIN" surface d.csv --params "$PARAMS" $V3 \
    --checkpoint other.partial --restart --quiet
check "... and removes it at the end" test ! -e other.partial

# MPI: two ranks give what one process gives
MPIRUN=$(command -v mpirun || true)
# Open MPI keeps allocations of its own until exit, which LeakSanitizer
# reports; leak checks are off for the ranks (ASan's other checks stay on)
MPI_ASAN="ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
MODULE="$(dirname "$BIN")/../lib/lugrefit_mpi.so"
if [ -n "$MPIRUN" ] && [ -f "$MODULE" ]; then
    ROOT=""
    [ "$(id -u)" = 0 ] && ROOT="--allow-run-as-root"
    MPI="env $MPI_ASAN $MPIRUN $ROOT --oversubscribe -np 2"
    expect_exit 0 "mpirun -np 2 surface (5-D)" $MPI "$BIN" surface d.csv --params "$PARAMS" $V5 \
        --threads 1 -o m2.csv --json --quiet
    mv out.txt m2.json
    check "two ranks: the CSV of one process, bit for bit" cmp -s m2.csv t1.csv
    check "... and its JSON but for the time" \
        cmp -s <(sed 's/"seconds": [^,]*,//' m2.json) <(sed 's/"seconds": [^,]*,//' t1.json)
    expect_exit 0 "mpirun -np 2 surface (3-D, text)" $MPI "$BIN" surface d.csv --params "$PARAMS" $V3 --quiet
    check "... prints once, what one process prints" cmp -s out.txt s3.txt
else
    echo "skip - MPI: no mpirun or no MPI module in this build (the build works without it)"
fi
finish
