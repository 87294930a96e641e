#!/usr/bin/env bash
# End-to-end checks of `lugrefit diagnose`: a synthetic test with a hidden
# thermal fade; the base fit is diagnosed, thermal is named first, the fit
# with it brings the rms to the noise, and that model is adequate.  Exit
# codes 64/65/66, --plots, -o.
# usage: bash diagnose.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u

BIN=${1:?usage: diagnose.sh LUGREFIT_BIN SRC_DIR WORK_DIR}
SRC=${2:?}
WORK=${3:?}
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
mkdir -p "$WORK" || exit 1
WORK=$(cd "$WORK" && pwd)/run # a fresh folder of our own for every run
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1

# Under LeakSanitizer builds: fontconfig (loaded by the cairo PNG driver)
# keeps its font cache until exit by design; do not count it as a leak.
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' >"$WORK/lsan.supp"
export LSAN_OPTIONS="suppressions=$WORK/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

. "$SRC/tests/support/clitest.sh"
cd "$WORK" || exit 1

PY=python3
command -v "$PY" >/dev/null 2>&1 || PY=

# ---------------------------------------------------------------- data
# the 13-kip damper of the thesis (SI) with a friction fade of 3e-6 per
# joule of stored heat, cooling with a 60 s time constant
cat >hidden.json <<'EOF'
{
  "format": "lugrefit-params/1",
  "model": "lugre+thermal",
  "parameters": {
    "sigma0": {"value": 1.5762e9, "unit": "N/m"},
    "sigma1": {"value": 2.0e5, "unit": "N.s/m"},
    "sigma2": {"value": 1.7513e5, "unit": "N.s/m"},
    "Fc": {"value": 53240, "unit": "N"},
    "Fs": {"value": 62275, "unit": "N"},
    "vs": {"value": 3.048e-3, "unit": "m/s"},
    "fade": {"value": 3.0e-6, "unit": "1/J"},
    "tau": {"value": 60, "unit": "s"}
  }
}
EOF
NOISE=266
expect_exit 0 "synth a 40 s test with a hidden thermal fade" \
    "$BIN" synth --params hidden.json --model lugre+thermal --program thesis --duration 40 \
    --rate 200 --noise $NOISE --seed 7 -o test.csv
expect_exit 0 "fit the base model" "$BIN" fit test.csv -o base.json
check "the base fit is above the noise (the fade is visible)" \
    sh -c "[ \"\$(sed -n 's/.*\"rms\": *\\([0-9.e+-]*\\).*/\\1/p' base.json | head -1 | cut -d. -f1)\" -gt 300 ]"

# ------------------------------------------------------------- --help
expect_exit 0 "diagnose --help" "$BIN" diagnose --help
check "help describes the likelihood-ratio test and the verdict" \
    sh -c "grep -q 'likelihood-ratio' out.txt && grep -q 'adequate' out.txt"
expect_exit 0 "diagnose is listed by lugrefit --help" "$BIN" --help
check "listing names diagnose" grep -q "^  diagnose " out.txt

# ------------------------------------------------------- the diagnosis
expect_exit 0 "diagnose --json the base fit" "$BIN" diagnose test.csv --params base.json --json
cp out.txt diag-base.json
if [ -n "$PY" ]; then
    check "JSON: the SPEC keys, thermal first, significant, material, not adequate" \
        "$PY" - diag-base.json $NOISE <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
noise = float(sys.argv[2])
for k in ("n", "rms", "noise_estimate", "rms_over_noise", "adequate", "regimes", "candidates", "data"):
    assert k in d, k
for r in d["regimes"]:
    for k in ("name", "n", "rms"):
        assert k in r, (k, r)
for c in d["candidates"]:
    for k in ("effect", "statistic", "p_value", "significant", "predicted_rms", "explanation"):
        assert k in c, (k, c)
for f in d["data"]:
    for k in ("kind", "severity", "message", "action"):
        assert k in f, (k, f)
c = d["candidates"][0]
assert c["effect"] == "thermal", c["effect"]
assert c["significant"] and c["p_value"] < 1e-6, c
assert abs(c["predicted_rms"] / noise - 1) < 0.1, c["predicted_rms"]
assert not d["adequate"]
assert d["rms_over_noise"] > 1.1
assert abs(d["noise_estimate"] / noise - 1) < 0.1, d["noise_estimate"]
assert d["verdict"]["kind"] == "add-effect" and d["verdict"]["effect"] == "thermal"
assert "--model lugre+thermal" in d["verdict"]["command"]
assert d["data"] == [], d["data"]
EOF
fi

expect_exit 0 "diagnose (text) the base fit" "$BIN" diagnose test.csv --params base.json
check "the note has its sections" \
    sh -c "grep -q '^Noise floor' out.txt && grep -q '^Where it fails' out.txt && grep -q '^Which effect is missing' out.txt"
check "the last line says what to add and how" \
    sh -c "tail -1 out.txt | grep -q '^add thermal: lugrefit fit test.csv --model lugre+thermal\$'"

# ------------------------------------------------------ add it, refit
expect_exit 0 "fit --model lugre+thermal" "$BIN" fit test.csv --model lugre+thermal -o thermal.json
if [ -n "$PY" ]; then
    check "the rms falls to within 10 % of the noise" "$PY" -c "
import json
d = json.load(open('thermal.json'))
assert abs(d['fit']['rms'] / $NOISE - 1) < 0.1, d['fit']['rms']
assert abs(d['parameters']['fade']['value'] / 3e-6 - 1) < 0.2, d['parameters']['fade']"
fi
expect_exit 0 "diagnose --json the thermal fit" "$BIN" diagnose test.csv --params thermal.json --json
cp out.txt diag-thermal.json
if [ -n "$PY" ]; then
    check "that model is adequate: nothing to add" "$PY" -c "
import json
d = json.load(open('diag-thermal.json'))
assert d['adequate'] is True, d['verdict']
assert d['rms_over_noise'] < 1.1
assert d['verdict']['kind'] == 'adequate'
assert all(not (c['significant'] and c['material']) for c in d['candidates'])
assert all(c['effect'] != 'thermal' for c in d['candidates'])"
fi
expect_exit 0 "diagnose (text) the thermal fit" "$BIN" diagnose test.csv --params thermal.json
check "the last line says adequate" \
    sh -c "tail -1 out.txt | grep -q '^adequate: the residual is at the noise floor; nothing to add\$'"

# ------------------------------------------- --candidates, -o, --plots
expect_exit 0 "--candidates offset,asymmetry" "$BIN" diagnose test.csv --params base.json \
    --candidates offset,asymmetry --json
if [ -n "$PY" ]; then
    check "only those two are tested" "$PY" -c "
import json
d = json.load(open('$WORK/out.txt'))
assert sorted(c['effect'] for c in d['candidates']) == ['asymmetry', 'offset'], d['candidates']"
fi
expect_exit 0 "-o start.json writes the refit of the suggestion" "$BIN" diagnose test.csv \
    --params base.json -o start.json
check "start.json is a lugre+thermal parameter set" \
    sh -c "grep -q '\"model\": \"lugre+thermal\"' start.json && grep -q '\"fade\"' start.json"
expect_exit 0 "fit --start start.json" "$BIN" fit test.csv --model lugre+thermal --start start.json
expect_exit 0 "--plots figs" "$BIN" diagnose test.csv --params base.json --plots figs
for w in time velocity stroke energy; do
    check "figs/diagnose-residual-$w.png is a PNG" is_png "figs/diagnose-residual-$w.png"
done
check "no temporary files left" no_leftovers figs

# ------------------------------------------------------------ failures
expect_exit 64 "no --params" "$BIN" diagnose test.csv
expect_exit 64 "no data file" "$BIN" diagnose --params base.json
expect_exit 64 "an unknown option" "$BIN" diagnose test.csv --params base.json --frobnicate
expect_exit 64 "an unknown candidate" "$BIN" diagnose test.csv --params base.json \
    --candidates thermal,nosuch
check "the message lists the known effects" grep -q "known:" err.txt
expect_exit 64 "a candidate the model already has" "$BIN" diagnose test.csv \
    --params thermal.json --candidates thermal
expect_exit 64 "--alpha out of range" "$BIN" diagnose test.csv --params base.json --alpha 2
expect_exit 66 "a missing data file" "$BIN" diagnose nosuch.csv --params base.json
expect_exit 66 "a missing parameter file" "$BIN" diagnose test.csv --params nosuch.json
printf 'time [s],stroke [m],force [N]\n0,0,0\n0.005,nan,1\n' >bad.csv
expect_exit 65 "a data file with a NaN" "$BIN" diagnose bad.csv --params base.json
printf '{"format": "lugrefit-params/1", "model": "lugre"}\n' >bad.json
expect_exit 65 "a parameter file without values" "$BIN" diagnose test.csv --params bad.json
: >plainfile
expect_exit 73 "--plots under a regular file" "$BIN" diagnose test.csv --params base.json \
    --plots plainfile/figs

finish
