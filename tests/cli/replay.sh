#!/usr/bin/env bash
# End-to-end: lugrefit replay (+ data flags, exit codes, no partial outputs).
# usage: replay.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
WORK=$W
. "$SRC/tests/support/clitest.sh"

cat > p.json <<'J'
{"format": "lugrefit-params/1", "model": "lugre",
 "parameters": {"sigma0": {"value": 1.5762e9, "unit": "N/m"},
  "sigma1": {"value": 2.0e5, "unit": "N.s/m"}, "sigma2": {"value": 1.7513e5, "unit": "N.s/m"},
  "Fc": {"value": 53240, "unit": "N"}, "Fs": {"value": 62275, "unit": "N"},
  "vs": {"value": 0.003048, "unit": "m/s"}}}
J
# a synthetic test with 300 N of noise and a coarse LVDT (1e-4 in)
"$BIN" synth --params p.json --duration 50 --noise 300N --quantize 1e-4in --seed 7 -o q.csv 2>/dev/null
check_eval "synth made the quantised test" '[ -s q.csv ] && [ -s q.truth.json ]'
"$BIN" synth --params p.json --duration 50 --noise 300N --seed 7 -o clean.csv 2>/dev/null

"$BIN" replay clean.csv --params p.json --json > r.json 2>err.txt
check_eval "replay --json parses" 'jget r.json "[\"rms\"]" >/dev/null'
rms=$(jget r.json '["rms"]')
check_eval "replay at the truth: rms within 3% of the 300 N noise ($rms)" \
  'python3 -c "import sys; sys.exit(0 if abs($rms/300-1) < 0.03 else 1)"'
check_eval "replay --json has n, ssr, rel_rms, seconds" \
  'python3 -c "import json; d=json.load(open(\"r.json\")); assert set(d)>={\"n\",\"ssr\",\"rms\",\"rel_rms\",\"seconds\"}"'
check_eval "stderr names the columns used" 'grep -q "stroke" err.txt && grep -q "force" err.txt'

naive=$("$BIN" replay q.csv --params p.json --json 2>/dev/null | python3 -c "import json,sys; print(json.load(sys.stdin)['rms'])")
auto=$("$BIN" replay q.csv --params p.json --smooth auto --json 2>/dev/null | python3 -c "import json,sys; print(json.load(sys.stdin)['rms'])")
check_eval "quantised stroke: --smooth auto within 25% of the noise ($auto N)" \
  'python3 -c "import sys; sys.exit(0 if $auto < 1.25*300 else 1)"'
check_eval "quantised stroke: naive differencing much worse ($naive N)" \
  'python3 -c "import sys; sys.exit(0 if $naive > 1.6*$auto else 1)"'

"$BIN" replay clean.csv --params p.json -o out.csv >/dev/null 2>&1
check_eval "-o writes the SPEC columns" \
  '[ "$(head -1 out.csv)" = "time [s],stroke [m],velocity [m/s],force_measured [N],force_model [N],residual [N],z [m]" ]'
check_eval "-o has one row per sample" '[ $(($(wc -l < out.csv) - 1)) = $(jget r.json "[\"n\"]") ]'

"$BIN" replay clean.csv --params p.json --window 10:20 --json > w.json 2>/dev/null
check_eval "--window keeps 10..20 s (2001 samples at 200 Hz)" '[ "$(jget w.json "[\"n\"]")" = 2001 ]'
"$BIN" replay clean.csv --params p.json --max-stroke 0.1in --json > m.json 2>/dev/null
check_eval "--max-stroke counts fewer samples" '[ "$(jget m.json "[\"n\"]")" -lt "$(jget r.json "[\"n\"]")" ]'

# exit codes and messages
check_eval "no arguments: 64" '[ $(code "$BIN" replay) = 64 ]'
check_eval "unknown option: 64" '[ $(code "$BIN" replay clean.csv --params p.json --bogus) = 64 ]'
check_eval "missing data file: 66" '[ $(code "$BIN" replay nope.csv --params p.json) = 66 ]'
check_eval "missing params file: 66" '[ $(code "$BIN" replay clean.csv --params nope.json) = 66 ]'
printf 'time [s],stroke [in],force [kip]\n0,0,0\n0.005,abc,0\n' > badcell.csv
check_eval "non-numeric cell: 65" '[ $(code "$BIN" replay badcell.csv --params p.json) = 65 ]'
check_eval "... message names file:line:column" 'grep -q "^lugrefit: badcell.csv:3:7: " err.txt'
check_eval "... in one line" '[ $(wc -l < err.txt) = 1 ]'
printf 'time [s],stroke,force [kip]\n0,0,0\n0.005,0,0\n' > nounit.csv
check_eval "unit missing: 65" '[ $(code "$BIN" replay nounit.csv --params p.json) = 65 ]'
check_eval "... --units fixes it" '[ $(code "$BIN" replay nounit.csv --params p.json --units stroke=in) = 0 ]'
sed 's/"N\/m"/"kN\/m"/' p.json > pk.json
check_eval "non-SI unit in the parameter file: 65" '[ $(code "$BIN" replay clean.csv --params pk.json) = 65 ]'
check_eval "... names sigma0" 'grep -q sigma0 err.txt'
check_eval "unwritable -o: 73" '[ $(code "$BIN" replay clean.csv --params p.json -o /nonexistent-dir/o.csv) = 73 ]'
echo old > keep.csv
"$BIN" replay badcell.csv --params p.json -o keep.csv >/dev/null 2>&1
check_eval "a failed run leaves an existing output untouched" '[ "$(cat keep.csv)" = old ]'
check_eval "no temporary files left behind" '[ -z "$(ls | grep tmp)" ]'
check_eval "--help exits 0 and teaches" '"$BIN" replay --help | grep -q "zero-order-hold"'
check_eval "--version" '"$BIN" --version | grep -q "^lugrefit [0-9]"'

finish
