#!/usr/bin/env bash
# End-to-end checks of `lugrefit surface`.
# usage: bash surface.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u

BIN=${1:?usage: surface.sh LUGREFIT_BIN SRC_DIR WORK_DIR}
SRC=${2:?}
WORK=${3:?}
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

# ---------------------------------------------------------------- data
# 20 s at 200 Hz of a 0.15 in sine stroke at 0.5 Hz and a smoothed
# friction force of about 12 kip, in the units of the lab exports.
DATA="$WORK/damper.csv"
awk 'BEGIN {
    print "# synthetic friction-damper test for the surface CLI test"
    print "time [s],stroke [in],force [kip]"
    pi = 3.141592653589793
    for (i = 0; i <= 4000; i++) {
        t = i / 200.0
        x = 0.15 * sin(2 * pi * 0.5 * t)
        v = 0.15 * 2 * pi * 0.5 * cos(2 * pi * 0.5 * t)
        e = exp(v / 0.02); th = (e - 1 / e) / (e + 1 / e)
        f = 12.0 * th + 0.9 * v + 0.05 * sin(7.3 * t)
        printf "%.4f,%.6f,%.5f\n", t, x, f
    }
}' >"$DATA"

PARAMS="$WORK/params.json"
cat >"$PARAMS" <<'EOF'
{
  "format": "lugrefit-params/1",
  "model": "lugre",
  "parameters": {
    "sigma0": {"value": 1.6e9, "unit": "N/m"},
    "sigma1": {"value": 2.0e5, "unit": "N.s/m"},
    "sigma2": {"value": 1.75e5, "unit": "N.s/m"},
    "Fc": {"value": 53000, "unit": "N"},
    "Fs": {"value": 62000, "unit": "N"},
    "vs": {"value": 0.003, "unit": "m/s"}
  }
}
EOF

PY=python3
command -v "$PY" >/dev/null 2>&1 || PY=

# ------------------------------------------------------------- --help
expect_exit 0 "--help" "$BIN" surface --help
check "--help explains SSR and shows an example" \
    grep -q "sum of squared residuals" "$WORK/out.txt"
check "--help lists the exit codes" grep -q "73 an output file" "$WORK/out.txt"

# ------------------------------------------------ default output (2-D)
expect_exit 0 "2-D map" "$BIN" surface "$DATA" --params "$PARAMS" \
    --vary Fs=4e4:8e4:21 --vary vs=1e-4:1e-1:15:log --quiet
cp "$WORK/out.txt" "$WORK/map.txt"
check "map has a title naming both axes" grep -q "SSR over Fs \[N\] (across) and vs \[m/s\] (up)" "$WORK/map.txt"
check "map has the minima table" grep -q "local minim" "$WORK/map.txt"
check "map marks the best minimum with 1" grep -q '|.*1.*|' "$WORK/map.txt"
check "map fits 80 columns" awk 'length($0) > 80 { exit 1 }' "$WORK/map.txt"
check "--quiet keeps stderr empty" test ! -s "$WORK/err.txt"

expect_exit 0 "narrow map" "$BIN" surface "$DATA" --params "$PARAMS" \
    --vary Fs=4e4:8e4:21 --vary vs=1e-4:1e-1:15:log --quiet --width 60
check "--width 60 map fits" awk '/^SSR over/ { m = 1 } /local minim.*best first/ { m = 0 } m && length($0) > 60 { exit 1 }' "$WORK/out.txt"

# ------------------------------------------------------------- --json
expect_exit 0 "2-D --json" "$BIN" surface "$DATA" --params "$PARAMS" \
    --vary Fs=4e4:8e4:21 --vary vs=1e-4:1e-1:15:log --json --quiet
cp "$WORK/out.txt" "$WORK/s2.json"
if [ -n "$PY" ]; then
    check "--json output is one valid JSON document" \
        "$PY" -c 'import json,sys; json.load(sys.stdin)' <"$WORK/s2.json"
    check "--json grid, ssr shape and minima sorted best first" "$PY" -c '
import json, sys
d = json.load(sys.stdin)
g = d["grid"]
assert g["x"]["name"] == "Fs" and g["x"]["unit"] == "N" and len(g["x"]["values"]) == 21
assert g["y"]["name"] == "vs" and g["y"]["unit"] == "m/s" and g["y"]["log"] is True
assert len(g["y"]["values"]) == 15
assert len(d["ssr"]) == 21 and all(len(row) == 15 for row in d["ssr"])
m = d["minima"]
assert len(m) >= 1
s = [e["ssr"] for e in m]
assert s == sorted(s), s
for e in m:
    assert "Fs" in e and "vs" in e and "ssr" in e
best = min(v for row in d["ssr"] for v in row if v is not None)
assert m[0]["ssr"] == best
assert abs(m[0]["Fs"] - g["x"]["values"][m[0]["index"][0]]) == 0
' <"$WORK/s2.json"
else
    bad "python3 is needed to check the JSON"
fi

expect_exit 0 "1-D --json" "$BIN" surface "$DATA" --params "$PARAMS" \
    --vary sigma2=0:4e5:17 --json --quiet
if [ -n "$PY" ]; then
    check "1-D --json: rows of one value, no y axis, minima sorted" "$PY" -c '
import json, sys
d = json.load(sys.stdin)
assert d["grid"]["dims"] == 1 and "y" not in d["grid"]
assert len(d["ssr"]) == 17 and all(len(r) == 1 for r in d["ssr"])
s = [e["ssr"] for e in d["minima"]]
assert s and s == sorted(s)
assert all("sigma2" in e for e in d["minima"])
' <"$WORK/out.txt"
fi

expect_exit 0 "1-D curve" "$BIN" surface "$DATA" --params "$PARAMS" --vary sigma2=0:4e5:17 --quiet
check "curve names the parameter with its unit" grep -q "sigma2 \[N.s/m\]" "$WORK/out.txt"

# -------------------------------------------------------- -o and --plot
expect_exit 0 "-o CSV and --plot PNG" "$BIN" surface "$DATA" --params "$PARAMS" \
    --vary Fs=4e4:8e4:11 --vary vs=1e-3:1e-2:7:log -o "$WORK/surface.csv" \
    --plot "$WORK/surface.png"
check "stderr notes the files written" grep -q "wrote $WORK/surface.csv" "$WORK/err.txt"
check "CSV exists" test -s "$WORK/surface.csv"
check "CSV header has units" test "$(head -n 1 "$WORK/surface.csv")" = "Fs [N],vs [m/s],ssr [N^2]"
check "CSV has one row per grid point" test "$(wc -l <"$WORK/surface.csv")" -eq 78
check "PNG exists" test -s "$WORK/surface.png"
check "PNG has the PNG signature" \
    test "$(head -c 8 "$WORK/surface.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a"
check "PNG has a plausible size" test "$(wc -c <"$WORK/surface.png")" -gt 10000

expect_exit 0 "1-D --plot" "$BIN" surface "$DATA" --params "$PARAMS" --vary vs=1e-4:1e-1:30:log \
    --plot "$WORK/curve.png" --quiet
check "1-D PNG exists" test -s "$WORK/curve.png"

# ---------------------------------------------------------- exit codes
expect_exit 64 "unknown parameter in --vary" "$BIN" surface "$DATA" --params "$PARAMS" --vary foo=1:2:3
check "the message names the parameter" grep -q "no parameter 'foo'" "$WORK/err.txt"
check "errors start with 'lugrefit: '" grep -q "^lugrefit: " "$WORK/err.txt"
expect_exit 64 "LO >= HI" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=8e4:4e4:11
expect_exit 64 "N < 2" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:1
expect_exit 64 "log with LO <= 0" "$BIN" surface "$DATA" --params "$PARAMS" --vary sigma2=0:1e5:5:log
expect_exit 64 "malformed --vary" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs
expect_exit 64 "six --vary" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:3 \
    --vary vs=1e-3:1e-2:3 --vary sigma2=1e5:2e5:3 --vary sigma0=1e9:2e9:3 --vary Fc=4e4:5e4:3 \
    --vary sigma1=0:1e5:3
expect_exit 64 "same parameter twice" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:3 \
    --vary Fs=5e4:6e4:3
expect_exit 64 "no --vary" "$BIN" surface "$DATA" --params "$PARAMS"
expect_exit 64 "no --params" "$BIN" surface "$DATA" --vary Fs=4e4:8e4:3
expect_exit 64 "bad --width" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:3 --width 5
expect_exit 64 "unknown option" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:3 --frobnicate
expect_exit 66 "missing data file" "$BIN" surface "$WORK/no-such.csv" --params "$PARAMS" --vary Fs=4e4:8e4:3
check "the message names the file" grep -q "no-such.csv" "$WORK/err.txt"
expect_exit 66 "missing params file" "$BIN" surface "$DATA" --params "$WORK/no-such.json" --vary Fs=4e4:8e4:3

expect_exit 73 "unwritable -o" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:3 \
    -o /nonexistent-dir/x.csv
check "nothing written to stdout on failure" test ! -s "$WORK/out.txt"
check "no /nonexistent-dir/x.csv" test ! -e /nonexistent-dir/x.csv
expect_exit 73 "unwritable --plot" "$BIN" surface "$DATA" --params "$PARAMS" --vary Fs=4e4:8e4:3 \
    --plot /nonexistent-dir/x.png
# A good -o beside a bad --plot: the run stops before writing anything.
expect_exit 73 "good -o with an unwritable --plot" "$BIN" surface "$DATA" --params "$PARAMS" \
    --vary Fs=4e4:8e4:3 -o "$WORK/partial.csv" --plot /nonexistent-dir/x.png
check "no partial CSV left behind" test ! -e "$WORK/partial.csv"
check "no temporary files left behind" test -z "$(find "$WORK" -name '*.tmp*')"

# An existing output survives a failed run untouched.
echo "keep me" >"$WORK/keep.csv"
expect_exit 66 "failed run with an existing -o" "$BIN" surface "$WORK/no-such.csv" \
    --params "$PARAMS" --vary Fs=4e4:8e4:3 -o "$WORK/keep.csv"
check "existing output untouched" test "$(cat "$WORK/keep.csv")" = "keep me"
check "still no temporary files" test -z "$(find "$WORK" -name '*.tmp*')"

finish
