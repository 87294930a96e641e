#!/bin/bash
# End-to-end checks of `lugrefit synth`.
#   bash synth.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1
SRC=$2
WORK=$3
rm -rf "$WORK"
mkdir -p "$WORK"
P="$SRC/datasets/friction-13kip.params.json"
. "$SRC/tests/support/clitest.sh"

# --- the default program: files, header, rows ----------------------------
expect_exit 0 "default synth" "$BIN" synth --params "$P" --noise 300N --quantize 1e-5in --seed 1 \
    -o "$WORK/a.csv"
check "a.csv written" test -s "$WORK/a.csv"
check "a.truth.json written (OUT without .csv)" test -s "$WORK/a.truth.json"
check "first line is a '#' comment saying synthetic" \
    grep -q -E '^# synthetic test history \(NOT a measurement\)' <(head -1 "$WORK/a.csv")
check "comment records the seed and the command" \
    grep -q -- '--seed 1' <(head -2 "$WORK/a.csv")
hdr=$(grep -v '^#' "$WORK/a.csv" | head -1)
check "header is the Taylor Devices shape (got '$hdr')" test "$hdr" = "time [s],stroke [in],force [kip]"
rows=$(grep -v '^#' "$WORK/a.csv" | tail -n +2 | wc -l)
check "10001 data rows for 50 s at 200 Hz (got $rows)" test "$rows" -eq 10001
last_t=$(tail -1 "$WORK/a.csv" | cut -d, -f1)
check "last time is 50 s (got $last_t)" awk -v t="$last_t" 'BEGIN { exit !(t == 50) }'
check "every row has 3 numeric fields" awk -F, '!/^#/ && !/^time/ && (NF != 3 || $1 !~ /^[0-9.]+$/ || $2 !~ /^-?[0-9.]+$/ || $3 !~ /^-?[0-9.]+$/) { exit 1 }' "$WORK/a.csv"
check "peak |stroke| is 0.2 in" awk -F, '!/^#/ && !/^time/ { a = $2 < 0 ? -$2 : $2; if (a > m) m = a } END { exit !(m > 0.19999 && m < 0.20001) }' "$WORK/a.csv"
check "force reaches about +-13 kip" awk -F, '!/^#/ && !/^time/ { if ($3 > hi) hi = $3; if ($3 < lo) lo = $3 } END { exit !(hi > 12.5 && hi < 15 && lo < -12.5 && lo > -15) }' "$WORK/a.csv"
check "stroke is quantised to 1e-5 in" awk -F, '!/^#/ && !/^time/ { k = $2 / 1e-5; d = k - int(k + (k < 0 ? -0.5 : 0.5)); if (d > 1e-6 || d < -1e-6) exit 1 }' "$WORK/a.csv"

# --- the truth file ---------------------------------------------------------
T="$WORK/a.truth.json"
if command -v python3 >/dev/null 2>&1; then
    check "truth is valid JSON, lugrefit-params/1, with a synth block" python3 - "$T" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "lugrefit-params/1", d["format"]
assert d["model"] == "lugre"
for k, u in [("sigma0", "N/m"), ("sigma1", "N.s/m"), ("sigma2", "N.s/m"),
             ("Fc", "N"), ("Fs", "N"), ("vs", "m/s")]:
    assert d["parameters"][k]["unit"] == u, k
assert abs(d["parameters"]["sigma0"]["value"] - 1.5762e9) < 1
s = d["synth"]
assert s["program"] == "thesis" and s["seed"] == 1 and s["samples"] == 10001
assert abs(s["force_noise"]["value"] - 300) < 1e-9
assert abs(s["stroke_quantum"]["value"] - 2.54e-7) < 1e-18
assert abs(s["realised"]["force_noise_rms"]["value"] - 300) < 9
EOF
else
    check "truth names its format" grep -q '"format": "lugrefit-params/1"' "$T"
    check "truth has a synth block" grep -q '"synth"' "$T"
fi
check "truth file is a usable --params file (synth reads it back)" \
    "$BIN" synth --params "$T" --program sine --duration 2 --quiet -o "$WORK/from-truth.csv"

# --- reproducibility --------------------------------------------------------
"$BIN" synth --params "$P" --noise 300N --quantize 1e-5in --seed 1 -o "$WORK/a2.csv" 2>/dev/null
sed -i 's#a2\.#a.#g' "$WORK/a2.csv" # the comment names the file; the data must match
check "same seed, same bytes" cmp -s "$WORK/a.csv" "$WORK/a2.csv"
"$BIN" synth --params "$P" --noise 300N --quantize 1e-5in --seed 2 -o "$WORK/b.csv" 2>/dev/null
check "different seed, different force" bash -c "! cmp -s <(grep -v '^#' '$WORK/a.csv' | cut -d, -f3) <(grep -v '^#' '$WORK/b.csv' | cut -d, -f3)"
check "different seed, same (thesis) stroke" cmp -s <(grep -v '^#' "$WORK/a.csv" | cut -d, -f1,2) <(grep -v '^#' "$WORK/b.csv" | cut -d, -f1,2)

# --- every program, units on the flags --------------------------------------
for prog in thesis sine chirp steps random; do
    expect_exit 0 "program $prog" "$BIN" synth --params "$P" --program "$prog" --duration 10 \
        --rate 100Hz --amplitude 5mm --noise 0.067kip --stroke-noise 1e-5in --seed 4 --quiet \
        -o "$WORK/p-$prog.csv"
    r=$(grep -v '^#' "$WORK/p-$prog.csv" | tail -n +2 | wc -l)
    check "$prog: 1001 rows for 10 s at 100 Hz (got $r)" test "$r" -eq 1001
done
expect_exit 0 "--units for the output" "$BIN" synth --params "$P" --program sine --duration 2 \
    --units time=ms,stroke=mm,force=N --quiet -o "$WORK/u.csv"
check "--units header" test "$(grep -v '^#' "$WORK/u.csv" | head -1)" = "time [ms],stroke [mm],force [N]"
check "sine peak 5.08 mm" awk -F, '!/^#/ && !/^time/ { a = $2 < 0 ? -$2 : $2; if (a > m) m = a } END { exit !(m > 5.079 && m < 5.0801) }' "$WORK/u.csv"

# --- a user stroke ------------------------------------------------------------
"$BIN" synth --params "$P" --program chirp --duration 10 --quiet -o "$WORK/clean.csv"
expect_exit 0 "--stroke FILE" "$BIN" synth --params "$P" --stroke "$WORK/clean.csv" --quiet \
    -o "$WORK/twin.csv"
# the twin's truth is integrated on the cubic spline through the chirp's
# samples, not on the chirp itself: the forces agree to the interpolation
# error: < 2.2 N = 5e-4 kip, largest at t = 0, where the chirp already moves
# and the natural end condition of the spline misses that velocity; with the
# replay truth they are equal
check "--stroke: same rows, same force (noise-free) up to the spline" bash -c "paste -d, <(grep -v '^#' '$WORK/clean.csv') <(grep -v '^#' '$WORK/twin.csv') | awk -F, 'NR > 1 { d = \$3 - \$6; if (d < 0) d = -d; if (\$1 != \$4 || d > 5e-4) exit 1; n++ } END { exit !(n == 2001) }'"
"$BIN" synth --params "$P" --program chirp --duration 10 --truth-model zoh --quiet -o "$WORK/clean-zoh.csv"
expect_exit 0 "--stroke FILE --truth-model zoh" "$BIN" synth --params "$P" --stroke "$WORK/clean-zoh.csv" \
    --truth-model zoh --quiet -o "$WORK/twin-zoh.csv"
check "--truth-model zoh: the same replay on the same samples, the same force" bash -c "paste -d, <(grep -v '^#' '$WORK/clean-zoh.csv') <(grep -v '^#' '$WORK/twin-zoh.csv') | awk -F, 'NR > 1 { d = \$3 - \$6; if (d < 0) d = -d; if (\$1 != \$4 || d > 1e-6) exit 1; n++ } END { exit !(n == 2001) }'"
check "the truth file says how the force was made" grep -q '"model": "continuous"' "$WORK/twin.truth.json"
check "... and the check solve's agreement" grep -q '"max_force_difference"' "$WORK/twin.truth.json"
check "the zoh truth says so" grep -q '"model": "zoh"' "$WORK/twin-zoh.truth.json"
check "--stroke: truth names the stroke file" grep -q '"stroke"' "$WORK/twin.truth.json"

# --- help ---------------------------------------------------------------------
expect_exit 0 "--help" "$BIN" synth --help
check "--help describes every program" bash -c "for p in thesis sine chirp steps random; do grep -q \"^  \$p \" '$WORK/out.txt' || exit 1; done"
check "--help has an example" grep -q 'example' "$WORK/out.txt"

# --- errors: exit codes, and nothing half-written -----------------------------
E="$WORK/errors"
mkdir -p "$E"
expect_exit 64 "unknown flag" "$BIN" synth --params "$P" --bogus -o "$E/x.csv"
expect_exit 64 "missing -o" "$BIN" synth --params "$P"
expect_exit 64 "missing --params" "$BIN" synth -o "$E/x.csv"
expect_exit 64 "flag without its value" "$BIN" synth --params "$P" -o
expect_exit 64 "unknown program" "$BIN" synth --params "$P" --program square -o "$E/x.csv"
expect_exit 64 "a force unit on a length" "$BIN" synth --params "$P" --stroke-noise 3N -o "$E/x.csv"
expect_exit 64 "negative noise" "$BIN" synth --params "$P" --noise -5N -o "$E/x.csv"
expect_exit 64 "frequency above Nyquist" "$BIN" synth --params "$P" --program sine --frequency 150 -o "$E/x.csv"
expect_exit 64 "--program with --stroke" "$BIN" synth --params "$P" --program sine --stroke "$WORK/clean.csv" -o "$E/x.csv"
expect_exit 64 "bad seed" "$BIN" synth --params "$P" --seed -3 -o "$E/x.csv"
expect_exit 64 "unknown model" "$BIN" synth --params "$P" --model coulomb -o "$E/x.csv"
expect_exit 64 "--between without --truth-model replay" "$BIN" synth --params "$P" --between linear -o "$E/x.csv"
expect_exit 64 "unknown --truth-model" "$BIN" synth --params "$P" --truth-model exact -o "$E/x.csv"
expect_exit 66 "missing --params file" "$BIN" synth --params "$E/nope.json" -o "$E/x.csv"
check "66 names the file" grep -q 'nope.json' "$WORK/err.txt"
expect_exit 66 "missing --stroke file" "$BIN" synth --params "$P" --stroke "$E/nope.csv" -o "$E/x.csv"
printf '{"format": "other/1", "model": "lugre"}\n' >"$E/bad.json"
expect_exit 65 "bad parameter file" "$BIN" synth --params "$E/bad.json" -o "$E/x.csv"
expect_exit 73 "unwritable -o" "$BIN" synth --params "$P" -o "$E/no-such-dir/x.csv"
check "73 message starts 'lugrefit: '" grep -q '^lugrefit: ' "$WORK/err.txt"
expect_exit 73 "unwritable truth" "$BIN" synth --params "$P" --truth "$E/no-such-dir/t.json" -o "$E/x.csv"
check "no history left without its truth" test ! -e "$E/x.csv"
check "no output from failed runs" test -z "$(ls -A "$E" | grep -v -E '^(bad\.json)$')"
check "no temporary files left" no_leftovers "$E"
check "no temporary files left in the work dir" no_leftovers "$WORK"

# an existing output is replaced only by a complete one
cp "$WORK/a.csv" "$E/keep.csv"
expect_exit 64 "failed run" "$BIN" synth --params "$P" --noise -1N -o "$E/keep.csv"
check "a failed run leaves the old file untouched" cmp -s "$WORK/a.csv" "$E/keep.csv"

finish
