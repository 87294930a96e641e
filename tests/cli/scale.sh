#!/usr/bin/env bash
# End-to-end checks of `lugrefit scale` (the similarity law, the thesis
# preset, the zero-volt design) and `lugrefit loops` (the MFD and MR loops).
# usage: bash scale.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u

BIN=${1:?usage: scale.sh LUGREFIT_BIN SRC_DIR WORK_DIR}
SRC=${2:?}
WORK=${3:?}
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
mkdir -p "$WORK" || exit 1
WORK=$(cd "$WORK" && pwd)/run
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' >"$WORK/lsan.supp"
export LSAN_OPTIONS="suppressions=$WORK/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
. "$SRC/tests/support/clitest.sh"
cd "$WORK" || exit 1
T1=$SRC/fits/thesis-table1-13kip.json

# ---- the preset reproduces Table 2 (fits/README.md's reading)
expect_exit 0 "scale --preset thesis-mfd200" "$BIN" scale "$T1" --preset thesis-mfd200 -o mfd.json
check_eval "the device file is an mfd" '[ "$(jget mfd.json "[\"model\"]")" = mfd ]'
check_eval "Table 2 exactly: sigma0 sigma1 sigma2 Fc Fs vs K C vmax" "python3 - <<'EOF'
import json
p = json.load(open('mfd.json'))['parameters']
want = {'sigma0': 5e7, 'sigma1': 1e4, 'sigma2': 6500, 'Fc': 1.6e5, 'Fs': 1.1697 * 1.6e5,
        'vs': 0.025, 'k': 2e5, 'c': 1e5, 'vmax': 12}
bad = [k for k, v in want.items() if abs(p[k]['value'] - v) > 1e-12 * v]
assert not bad, bad
assert all('from' in p[k] for k in p), [k for k in p if 'from' not in p[k]]
EOF"
check_eval "the scaling block records the factors" \
    '[ "$(jget mfd.json "[\"scaling\"][\"mode\"]")" = "preset thesis-mfd200" ]'

# ---- loops of the preset: peaks at 12 V and 0 V in the thesis's sine test
expect_exit 0 "loops of the preset" "$BIN" loops mfd.json --json -o loops.csv --plot loops.png
cp "$WORK/out.txt" loops.json
check_eval "loops.png is a PNG" 'is_png loops.png'
check_eval "loops.csv has 5 voltages" '[ "$(grep -v "^#" loops.csv | tail -n +2 | cut -d, -f1 | sort -u | wc -l)" = 5 ]'
check_eval "peak at 12 V: 0.8-1.05 x 200 kN (measured 170.6 kN); at 0 V 7.0-7.8 kN (k x + c v)" "python3 - <<'EOF'
import json
L = {round(l['volt'], 6): l for l in json.load(open('loops.json'))['loops']}
print('    peak at 12 V %.1f kN, at 0 V %.2f kN' % (L[12]['peak'] / 1e3, L[0]['peak'] / 1e3))
assert 160e3 <= L[12]['peak'] <= 210e3
assert 7.0e3 <= L[0]['peak'] <= 7.8e3
assert all(L[a]['peak'] < L[b]['peak'] and L[a]['energy'] < L[b]['energy']
           for a, b in [(0, 3), (3, 6), (6, 9), (9, 12)])
EOF"

# ---- 2.1's 20 kN at 0 V
expect_exit 0 "scale --zero-volt-force 20kN" "$BIN" scale "$T1" --preset thesis-mfd200 \
    --zero-volt-force 20kN -o mfd20.json
check_eval "it says what K and C would need, and measures the 0 V peak" 'grep -q "0 V: peak 20 kN" out.txt'
expect_exit 0 "loops at 0 and 100 %" "$BIN" loops mfd20.json --voltages 0,100% --json
check_eval "the 0 V peak is 20 kN (1e-6): k and c are solved in the rating test itself" "python3 -c \"
import json
L = json.load(open('out.txt'))['loops']
print('    0 V %.4f kN, 12 V %.1f kN' % (L[0]['peak'] / 1e3, L[1]['peak'] / 1e3))
assert abs(L[0]['peak'] - 20e3) < 1e-6 * 20e3\""

expect_exit 64 "--force where sigma2*v alone exceeds --zero-volt-force" "$BIN" scale \
    "$SRC/fits/friction-13kip.json" --force 200kN --zero-volt-force 20kN -o no.json
check_eval "... says why" 'grep -q "cannot both be met: the element.s viscous sigma2\*v grows" err.txt'

# ---- --force rates the device in the rating test (the review: 175.7 kN for 200 kN)
expect_exit 0 "scale --force 200kN with k, c and a lag" "$BIN" scale "$SRC/fits/friction-13kip.json" \
    --force 200kN --k 200kN/m --c 50kN.s/m --tau-v 20ms -o rated.json
check_eval "scale prints the peak it produces at full voltage and at 0 V" \
    'grep -q "full voltage (12 V): peak 200 kN" out.txt && grep -q "^  0 V: peak" out.txt'
expect_exit 0 "its loops at 12 V" "$BIN" loops rated.json --voltages 12 --json
check_eval "... peak at 200 kN (1e-6), as scaling.rating_test records" "python3 - <<'EOF'
import json
L = json.load(open('out.txt'))['loops']
r = json.load(open('rated.json'))['scaling']['rating_test']
print('    loops at 12 V: %.6f kN; recorded %.6f kN' % (L[0]['peak'] / 1e3, r['full_voltage_peak'] / 1e3))
assert abs(L[0]['peak'] - 200e3) < 0.2 and abs(r['full_voltage_peak'] - L[0]['peak']) < 1e-6 * 2e5
EOF"
expect_exit 0 "Table 1, k 200 kN/m, c 100 kN.s/m: --force 200kN" "$BIN" scale "$T1" --force 200kN \
    --k 200kN/m --c 100kN.s/m -o rated1.json
expect_exit 0 "... loops" "$BIN" loops rated1.json --voltages 12 --json
check_eval "... peak at 200 kN (was 186.1 kN)" "python3 -c \"
import json
assert abs(json.load(open('out.txt'))['loops'][0]['peak'] - 200e3) < 0.2\""

# ---- an MFD scaled keeps its spring, dashpot and actuator lag (the review: all 0)
expect_exit 0 "scale an MFD by 1" "$BIN" scale rated.json --force-scale 1 -o same-mfd.json
check_eval "k, c, tau_v, vmax and the element are kept, bit for bit" "python3 - <<'EOF'
import json
a = json.load(open('rated.json'))['parameters']
b = json.load(open('same-mfd.json'))['parameters']
assert (a['k']['value'], a['c']['value'], a['tau_v']['value']) == (2e5, 5e4, 0.02)
bad = [k for k in a if a[k]['value'] != b[k]['value']]
assert not bad, bad
assert 'rated.json' in b['k']['from'], b['k']['from']
EOF"
expect_exit 0 "scale an MFD by force 2, length 4, velocity 0.5" "$BIN" scale rated.json --force-scale 2 \
    --length-scale 4 --velocity-scale 0.5 -o big-mfd.json
check_eval "... k x lF/lx, c x lF/lv, tau_v x lx/lv" "python3 - <<'EOF'
import json
a = json.load(open('rated.json'))['parameters']
b = json.load(open('big-mfd.json'))['parameters']
for name, f in (('k', 2 / 4), ('c', 2 / 0.5), ('tau_v', 4 / 0.5), ('vmax', 1)):
    assert abs(b[name]['value'] - a[name]['value'] * f) <= 1e-15 * abs(a[name]['value'] * f), name
EOF"
expect_exit 0 "a flag replaces the MFD's part" "$BIN" scale rated.json --force-scale 1 --c 1kN.s/m -o c1.json
check_eval "... c is the flag's, k the MFD's" "python3 -c \"
import json
p = json.load(open('c1.json'))['parameters']
assert p['c']['value'] == 1000 and p['c']['from'] == '--c' and p['k']['value'] == 2e5\""

# ---- the similarity law: identity at 1, scale and scale back
expect_exit 0 "scale --force-scale 1" "$BIN" scale "$T1" --force-scale 1 -o same.json
check_eval "factor 1 is the identity" "python3 - <<'EOF'
import json
a = json.load(open('$T1'))['parameters']
b = json.load(open('same.json'))['parameters']
assert all(a[k]['value'] == b[k]['value'] for k in a), [(k, a[k]['value'], b[k]['value']) for k in a]
EOF"
expect_exit 0 "scale up by force, length, velocity" "$BIN" scale "$T1" --force-scale 6.4 \
    --length-scale 3 --velocity-scale 0.5 -o up.json
expect_exit 0 "and back" "$BIN" scale up.json --force-scale 0.15625 --length-scale 0.3333333333333333 \
    --velocity-scale 2 -o back.json
check_eval "scaling back returns the original (1e-14)" "python3 - <<'EOF'
import json
a = json.load(open('$T1'))['parameters']
b = json.load(open('back.json'))['parameters']
assert all(abs(a[k]['value'] - b[k]['value']) <= 1e-14 * abs(a[k]['value']) for k in a)
EOF"

# ---- the MR damper
expect_exit 0 "loops --damper mr" "$BIN" loops --damper mr --json --plot mr.png
check_eval "the MR damper, settled: -199.9 kN at vmax (its '200 kN', the preload included), +176.8 kN the other way" "python3 - <<'EOF'
import json
L = json.load(open('out.txt'))['loops']
for l in L:
    print('    MR %.4g V: max %+.1f kN, min %+.1f kN, %d cycles, change %.2g, settled %s'
          % (l['volt'], l['fmax'] / 1e3, l['fmin'] / 1e3, l['cycles'], l['change'], l['settled']))
assert all(l['settled'] and l['change'] < 1e-5 and l['cycles'] > 3 for l in L)
assert abs(L[-1]['fmin'] + 199.9e3) < 0.1e3 and abs(L[-1]['fmax'] - 176.8e3) < 0.1e3
assert abs(L[0]['fmin'] + 48.0e3) < 0.1e3 and abs(L[0]['fmax'] - 24.9e3) < 0.1e3
EOF"
check_eval "mr.png is a PNG" 'is_png mr.png'
check_eval "the figures' legends are not cut at the edges (8 px free)" \
    'python3 "$SRC/tests/support/png_margins.py" mr.png 8 && python3 "$SRC/tests/support/png_margins.py" loops.png 8'
expect_exit 0 "loops at twelve voltages (three legend rows)" "$BIN" loops mfd.json \
    --voltages 0,1,2,3,4,5,6,7,8,9,10,12 --plot many.png --quiet
check_eval "... the legend fits the page too" 'python3 "$SRC/tests/support/png_margins.py" many.png 8'
expect_exit 0 "loops --cycles 3 (fixed)" "$BIN" loops --damper mr --cycles 3 --voltages 0
check_eval "... says the 0 V loop has not settled" 'grep -q "not settled" out.txt'

# ---- errors
expect_exit 64 "neither --preset nor --force" "$BIN" scale "$T1" -o x.json
expect_exit 64 "both --preset and --force" "$BIN" scale "$T1" --preset thesis-mfd200 --force 1kN -o x.json
expect_exit 64 "a bad --k" "$BIN" scale "$T1" --force 200kN --k 3parsecs -o x.json
expect_exit 66 "a missing fit" "$BIN" scale nothere.json --force 200kN -o x.json
check_eval "... says why (errno)" 'grep -q "nothere.json: .*No such file or directory" err.txt'
expect_exit 64 "scale --amplitude 0" "$BIN" scale "$T1" --force 200kN --amplitude 0 -o x.json
expect_exit 64 "--force the spring alone exceeds" "$BIN" scale "$T1" --force 200kN --k 1e9 -o x.json
check_eval "... says so" 'grep -q "leaves nothing for the friction element" err.txt'
expect_exit 64 "loops --voltages ''" "$BIN" loops mfd.json --voltages ""
check_eval "... says why" 'grep -q "at least one voltage" err.txt'
expect_exit 64 "loops --plot x.svg (PNG only)" "$BIN" loops mfd.json --plot x.svg
check_eval "... says so, and writes nothing" 'grep -q "PNG" err.txt && [ ! -e x.svg ]'
expect_exit 64 "loops -o f --plot f" "$BIN" loops mfd.json -o same.png --plot ./same.png
check_eval "... nothing written" '[ ! -e same.png ]'
expect_exit 64 "loops --frequency 1e6 (too few steps per cycle: usage)" "$BIN" loops mfd.json --frequency 1e6
check_eval "... with the help hint" 'grep -q "lugrefit loops --help" err.txt'
expect_exit 64 "loops --cycles 0" "$BIN" loops mfd.json --cycles 0
expect_exit 64 "--damper mr with an MFD file" "$BIN" loops mfd.json --damper mr
check_eval "nothing half-written" 'no_leftovers .'
finish
