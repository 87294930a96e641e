#!/usr/bin/env bash
# End-to-end checks of `lugrefit compare` and of `lugrefit fit --report
# FIT.md --plots DIR`.
# usage: bash compare.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u

BIN=${1:?usage: compare.sh LUGREFIT_BIN SRC_DIR WORK_DIR}
SRC=${2:?}
WORK=${3:?}
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
mkdir -p "$WORK" || exit 1
WORK=$(cd "$WORK" && pwd)/run # a fresh folder of our own for every run
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
: "$SRC"

# Under LeakSanitizer builds: fontconfig (loaded by the cairo PNG driver)
# keeps its font cache until exit by design; do not count it as a leak.
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' >"$WORK/lsan.supp"
export LSAN_OPTIONS="suppressions=$WORK/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

. "$SRC/tests/support/clitest.sh"

PY=python3
command -v "$PY" >/dev/null 2>&1 || PY=

# ---------------------------------------------------------------- data
# the 13-kip damper of the thesis (SI), and the same with Fs 10 % high
cat >"$WORK/truth.json" <<'EOF'
{
  "format": "lugrefit-params/1",
  "model": "lugre",
  "parameters": {
    "sigma0": {"value": 1.5762e9, "unit": "N/m"},
    "sigma1": {"value": 2.0e5, "unit": "N.s/m"},
    "sigma2": {"value": 1.7513e5, "unit": "N.s/m"},
    "Fc": {"value": 53240, "unit": "N"},
    "Fs": {"value": 62275, "unit": "N"},
    "vs": {"value": 3.048e-3, "unit": "m/s"}
  }
}
EOF
sed 's/"value": 62275/"value": 68502.5/' "$WORK/truth.json" >"$WORK/wrong-Fs.json"
DATA="$WORK/damper.csv"
expect_exit 0 "synth makes a 30 s thesis-like test" \
    "$BIN" synth --params "$WORK/truth.json" --program thesis --duration 30 --rate 200 \
    --noise 266 --seed 3 -o "$DATA"

# ------------------------------------------------------------- --help
expect_exit 0 "compare --help" "$BIN" compare --help
check "help explains AIC/BIC and the noise ratio" \
    grep -q "rms / noise" "$WORK/out.txt"
check "help gives the AIC formula" grep -q "AIC = n ln(SSR/n) + 2k" "$WORK/out.txt"
expect_exit 0 "compare is listed by lugrefit --help" "$BIN" --help
check "listing names compare" grep -q "^  compare " "$WORK/out.txt"
expect_exit 0 "fit --help" "$BIN" fit --help
check "fit --help documents --report and --plots" \
    sh -c "grep -q -- '--report FIT.md' '$WORK/out.txt' && grep -q -- '--plots DIR' '$WORK/out.txt'"

# ----------------------------------------------------------- compare
expect_exit 0 "compare text" "$BIN" compare "$DATA" --params "$WORK/truth.json" \
    --params "$WORK/wrong-Fs.json"
check "text table has the rows" \
    sh -c "grep -q '^rms \[N\]' '$WORK/out.txt' && grep -q '^AIC' '$WORK/out.txt' && grep -q 'near reversal' '$WORK/out.txt'"
check "text names the columns after the files" \
    sh -c "grep -q 'truth.json' '$WORK/out.txt' && grep -q 'wrong-Fs.json' '$WORK/out.txt'"
cp "$WORK/out.txt" "$WORK/compare.txt"

expect_exit 0 "compare --json" "$BIN" compare "$DATA" --params "$WORK/truth.json" \
    --params "$WORK/wrong-Fs.json" --json
cp "$WORK/out.txt" "$WORK/compare.json"
if [ -n "$PY" ]; then
    check "--json parses and ranks the truth first (rms, AIC, BIC), regimes add up" \
        "$PY" - "$WORK/compare.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
a, b = d["sets"]
assert a["name"].endswith("truth.json") and b["name"].endswith("wrong-Fs.json"), d
assert a["model"] == "lugre" and a["k"] == 6
for key in ("rms", "aic", "bic", "rel_rms", "rms_over_noise"):
    assert a[key] < b[key], key
assert abs(a["rms_over_noise"] - 1) < 0.1, a["rms_over_noise"]
assert abs(a["rms"] / 266 - 1) < 0.05, a["rms"]
names = [r["name"] for r in a["regimes"]]
assert names == ["sticking", "sliding +", "sliding -", "near reversal"], names
n = {r["name"]: r["n"] for r in a["regimes"]}
assert n["sticking"] + n["sliding +"] + n["sliding -"] == a["n"] == d["n"], (n, a["n"])
assert 0 < n["near reversal"] < a["n"]
assert d["data"].endswith("damper.csv") and d["noise_estimate"] > 0
EOF
else
    check "--json is one JSON object" grep -q '^{"data": ' "$WORK/compare.json"
fi

expect_exit 0 "compare with one set" "$BIN" compare "$DATA" --params "$WORK/truth.json" --json
expect_exit 0 "compare with a --window" "$BIN" compare "$DATA" --params "$WORK/truth.json" \
    --window 5:25 --json
if [ -n "$PY" ]; then
    check "--window shrinks n" "$PY" -c "
import json,sys
d = json.load(open('$WORK/out.txt'))
assert 3900 < d['n'] < 4100, d['n']"
fi

# ------------------------------------------------------- exit codes
expect_exit 64 "no --params" "$BIN" compare "$DATA"
expect_exit 64 "no data file" "$BIN" compare --params "$WORK/truth.json"
expect_exit 64 "unknown option" "$BIN" compare "$DATA" --params "$WORK/truth.json" --bogus
expect_exit 64 "two data files" "$BIN" compare "$DATA" "$DATA" --params "$WORK/truth.json"
expect_exit 64 "--params without a value" "$BIN" compare "$DATA" --params
check "usage error says lugrefit:" grep -q "^lugrefit: " "$WORK/err.txt"
expect_exit 66 "missing data file" "$BIN" compare "$WORK/nope.csv" --params "$WORK/truth.json"
expect_exit 66 "missing parameter file" "$BIN" compare "$DATA" --params "$WORK/nope.json"
check "the message names the missing file" grep -q "nope.json" "$WORK/err.txt"
printf '{"format": "lugrefit-params/1", "model": "lugre", "parameters": {' >"$WORK/broken.json"
expect_exit 65 "malformed parameter file" "$BIN" compare "$DATA" --params "$WORK/broken.json"
printf 'time,stroke,force\n0,0,0\n0.005,0.001,1\n' >"$WORK/nounits.csv"
expect_exit 65 "data without units" "$BIN" compare "$WORK/nounits.csv" --params "$WORK/truth.json"
printf 'time [s],stroke [in]\n0,0\n0.005,0.001\n0.01,0.002\n' >"$WORK/noforce.csv"
expect_exit 65 "data without a force column" "$BIN" compare "$WORK/noforce.csv" \
    --params "$WORK/truth.json"

# --------------------------------------------- fit --report --plots
cd "$WORK" || exit 1
expect_exit 0 "fit --report r.md --plots figs" "$BIN" fit damper.csv -o fit.json --report r.md \
    --plots figs
check "r.md written" test -s r.md
check "the fit's text output mentions the report" grep -q "wrote r.md" "$WORK/out.txt"
for f in fit-1-force fit-1-residual-velocity surface-sigma0 surface-sigma1 surface-sigma2 \
    surface-Fs-vs; do
    check "figs/$f.png is a PNG" is_png "figs/$f.png"
    check "r.md links figs/$f.png" grep -q "](figs/$f.png)" r.md
done
for s in "## Data" "## Method" "## Fit quality" "## Parameters" "### Identifiability" \
    "## Correlations" "## Residual surfaces" "### SSR against sigma0" \
    "### SSR against sigma1" "### SSR against sigma2" "### SSR over Fs and vs"; do
    check "r.md has '$s'" grep -q "^$s" r.md
done
check "r.md records the command" grep -q "^lugrefit fit damper.csv -o fit.json --report r.md --plots figs" r.md
check "r.md names the data's sha256" \
    sh -c "grep -q \"\$(sha256sum damper.csv | cut -c1-64)\" r.md"
check "no temporary files left" sh -c "! ls -a . figs | grep -q '\\.tmp'"

# the report in another folder finds the figures relatively
mkdir -p sub
expect_exit 0 "fit --report sub/r.md --plots figs2 --json" "$BIN" fit damper.csv \
    --report sub/r.md --plots figs2 --json
check "links are relative to the report" grep -q "](../figs2/surface-Fs-vs.png)" sub/r.md
if [ -n "$PY" ]; then
    check "--json output is still the parameter set" "$PY" -c "
import json
d = json.load(open('$WORK/out.txt'))
assert d['format'] == 'lugrefit-params/1'"
fi
expect_exit 73 "--report into a missing folder" "$BIN" fit damper.csv --report nodir/x/r.md
: >plainfile
expect_exit 73 "--plots under a regular file" "$BIN" fit damper.csv --plots plainfile/figs

finish
