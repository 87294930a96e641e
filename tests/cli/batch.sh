#!/usr/bin/env bash
# End-to-end checks of `lugrefit fit --batch DIR -o OUTDIR`: a small batch
# of synthetic devices (continuous-stroke truth) with one planted outlier,
# flagged and no other; the outputs (parameter sets, diagnoses, summary);
# resuming without refitting; the same bits on one thread and two and on
# two MPI ranks; the errors.
# usage: bash batch.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=${1:?usage: batch.sh LUGREFIT_BIN SRC_DIR WORK_DIR}
SRC=${2:?}
WORK=${3:?}
mkdir -p "$WORK" || exit 1
WORK=$(cd "$WORK" && pwd)/run
rm -rf "$WORK"
mkdir -p "$WORK/tests" || exit 1
. "$SRC/tests/support/clitest.sh"
cd "$WORK" || exit 1
# the JSON files of two output folders are equal but for the times they took
same_json() {
    python3 - "$1" "$2" <<'PY'
import glob, json, os, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in ("seconds", "timing")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
a, b = sys.argv[1], sys.argv[2]
names = sorted(os.path.basename(f) for f in glob.glob(a + "/dev-*.json"))
assert names and names == sorted(os.path.basename(f) for f in glob.glob(b + "/dev-*.json"))
for n in names:
    assert strip(json.load(open(a + "/" + n))) == strip(json.load(open(b + "/" + n))), n
PY
}
command -v python3 >/dev/null 2>&1 || { echo "skip - python3 is needed to make the batch"; exit 0; }

# 12 devices of one design with a manufacturing spread; dev-07's lining is worn
python3 - "$SRC/datasets/friction-13kip.params.json" <<'PY'
import json, random, sys
base = json.load(open(sys.argv[1]))
rng = random.Random(7)
for k in range(1, 13):
    p = json.loads(json.dumps(base))
    q = p["parameters"]
    for name, s in {"Fc": 0.015, "Fs": 0.015, "sigma0": 0.08, "sigma2": 0.04, "vs": 0.04}.items():
        q[name]["value"] *= 1.0 + rng.gauss(0.0, s)
    if k == 7:
        q["Fc"]["value"] *= 0.8
        q["Fs"]["value"] *= 0.8
    json.dump(p, open("dev-%02d.json" % k, "w"))
PY
for k in $(seq -w 1 12); do
    "$BIN" synth --params "dev-$k.json" --program thesis --duration 12 --rate 200 --noise 300N \
        --seed "$k" -o "tests/dev-$k.csv" --quiet || exit 1
    rm -f "tests/dev-$k.truth.json"
done

expect_exit 0 "fit --batch of 12 tests" "$BIN" fit --batch tests -o fits --threads 2
cp out.txt summary1.txt
check "a parameter set and a diagnosis per test" \
    test "$(ls fits/dev-*.json | grep -vc diagnosis)" -eq 12 -a "$(ls fits/dev-*.diagnosis.json | wc -l)" -eq 12
check "the parameter sets are ordinary ones (replay reads them)" \
    "$BIN" replay tests/dev-03.csv --params fits/dev-03.json --json --quiet
check "summary.csv and summary.json" test -s fits/summary.csv -a -s fits/summary.json
check "summary.csv: a header and a row per device" test "$(wc -l <fits/summary.csv)" -eq 13
check "the table lists every device" test "$(grep -c '^dev-' summary1.txt)" -eq 12
check "the worn lining is flagged, with the reason" \
    grep -q "dev-07.csv: Fc 2[0-9]% below the batch median" summary1.txt
check "... and no other device" grep -q "^1 device flagged" summary1.txt
check "the batch's medians and spreads" grep -q "robust spread" summary1.txt
check "JSON: one flagged device, dev-07, on a parameter" python3 -c '
import json
d = json.load(open("fits/summary.json"))
f = [r for r in d["rows"] if r["flags"]]
assert d["devices"] == 12 and d["flagged"] == 1 and len(f) == 1, f
assert f[0]["file"] == "dev-07.csv" and f[0]["flags"] == ["param"], f[0]
r = d["rows"][0]
assert r["verdict"] == "adequate" and 0.8 < r["rms_over_noise"] < 1.25, r
p = r["parameters"]["Fc"]
assert p["ci95"][0] < p["value"] < p["ci95"][1] and p["identifiable"]
'
check "every 95 % interval of Fc covers its device's truth" python3 -c '
import json
bad = []
for k in range(1, 13):
    t = json.load(open("dev-%02d.json" % k))["parameters"]["Fc"]["value"]
    f = json.load(open("fits/dev-%02d.json" % k))["parameters"]["Fc"]
    if not (f["ci95"][0] <= t <= f["ci95"][1]):
        bad.append((k, t, f["ci95"]))
assert len(bad) <= 1, bad   # 95 %: one miss in 12 is chance
'
check "progress and the files written go to stderr" grep -q "wrote .*summary.csv" err.txt

# resume: nothing to do the second time; a changed test is fitted again
expect_exit 0 "the same command again" "$BIN" fit --batch tests -o fits --threads 2
check "... fits nothing again" grep -q "12 of 12 tests already fitted" err.txt
check "... and prints the same table" cmp -s out.txt summary1.txt
cp fits/summary.csv summary1.csv
"$BIN" synth --params dev-05.json --program thesis --duration 12 --rate 200 --noise 300N \
    --seed 99 -o tests/dev-05.csv --quiet && rm -f tests/dev-05.truth.json
expect_exit 0 "a test changed" "$BIN" fit --batch tests -o fits --threads 2
check "... only that one is fitted again" grep -q "11 of 12 tests already fitted" err.txt

# threads and ranks: the same bits
expect_exit 0 "--restart on one thread" "$BIN" fit --batch tests -o fits1 --threads 1 --restart --quiet
expect_exit 0 "on two threads" "$BIN" fit --batch tests -o fits2 --threads 2 --quiet
check "one thread and two: the same summary" cmp -s fits1/summary.csv fits2/summary.csv
check "... and the same parameter sets and diagnoses (but for the times)" same_json fits1 fits2
MPIRUN=$(command -v mpirun || true)
# Open MPI keeps allocations of its own until exit, which LeakSanitizer
# reports; leak checks are off for the ranks (ASan's other checks stay on)
MPI_ASAN="ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
if [ -n "$MPIRUN" ] && [ -f "$(dirname "$BIN")/../lib/lugrefit_mpi.so" ]; then
    ROOT=""
    [ "$(id -u)" = 0 ] && ROOT="--allow-run-as-root"
    expect_exit 0 "mpirun -np 2 fit --batch" env "$MPI_ASAN" $MPIRUN $ROOT --oversubscribe -np 2 "$BIN" fit --batch \
        tests -o fitsm --threads 1 --quiet
    check "two ranks: the summary of one process" cmp -s fitsm/summary.csv fits1/summary.csv
    check "... and its parameter sets and diagnoses" same_json fits1 fitsm
else
    echo "skip - MPI: no mpirun or no MPI module in this build"
fi

# errors
expect_exit 64 "--batch without -o" "$BIN" fit --batch tests
mkdir -p empty
expect_exit 66 "a folder without tests" "$BIN" fit --batch empty -o x
check "... says so" grep -q "no CSV files" err.txt
expect_exit 64 "a data file with --batch" "$BIN" fit tests/dev-01.csv --batch tests -o x
expect_exit 64 "--restart without --batch" "$BIN" fit tests/dev-01.csv --restart
: >file
expect_exit 73 "-o naming a file" "$BIN" fit --batch tests -o file
printf 'time [s],stroke [in],force [kip]\n0,0,0\n0.005,nope,1\n' >tests/broken.csv
expect_exit 0 "a broken test does not stop the batch" "$BIN" fit --batch tests -o fits --quiet
check "... it is listed as failed, with the reason" grep -q "broken.csv *failed: .*nope" out.txt
finish
