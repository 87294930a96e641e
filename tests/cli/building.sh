#!/usr/bin/env bash
# End-to-end: lugrefit building (runs, JSON, the study, convergence, figures,
# histories, devices from scale and fitted sets, exit codes and messages).
# usage: building.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
WORK=$W
. "$SRC/tests/support/clitest.sh"
# under the sanitizer build: PLplot's font libraries keep their caches
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' >"$WORK/lsan.supp"
export LSAN_OPTIONS="suppressions=$WORK/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
EC="$SRC/../shared/datasets/ground-motions/elCentro.AT2"
MFD="$SRC/fits/thesis-table2-mfd200.json"
MR="$SRC/fits/mr-bouc-wen-200kN.json"
py() { python3 -c "import json,sys; d=json.load(open('$1')); $2"; }

# the default: the thesis's building, the synthetic record, the Table 2 MFD
"$BIN" building > def.txt 2> def.err
check_eval "default run (no files) succeeds" '[ $? = 0 ] && grep -q "peak inter-storey drift" def.txt'
check_eval "... says the record is the synthetic one" 'grep -q "synthetic" def.err'
"$BIN" building --json > def.json 2>/dev/null
check_eval "--json has the SPEC keys" \
  'py def.json "assert set(d) >= {\"peak_drift\",\"peak_accel\",\"peak_disp\",\"uncontrolled\",\"reduction_drift_pct\",\"peak_device_force\"}; assert len(d[\"peak_drift\"]) == 3"'
"$BIN" building --control none --json > none.json 2>/dev/null
check_eval "--control none --json has the SPEC keys too (uncontrolled = the run, reductions 0)" \
  'py none.json "assert set(d) >= {\"peak_drift\",\"peak_accel\",\"peak_disp\",\"uncontrolled\",\"reduction_drift_pct\",\"peak_device_force\"}; assert d[\"uncontrolled\"][\"peak_drift\"] == d[\"peak_drift\"] and d[\"reduction_drift_pct\"] == [0, 0, 0] and d[\"peak_device_force\"] == []"'
check_eval "... energy balance closes within 1 %" 'py def.json "assert d[\"energy\"][\"balance\"] < 0.01"'
check_eval "... the default step is 2.5 ms, 40 s" 'py def.json "assert d[\"dt\"] == 0.0025 and abs(d[\"duration\"] - 40) < 1e-9"'

if [ -r "$EC" ]; then
  "$BIN" building --ground "$EC" --json > ec.json 2>/dev/null
  check_eval "El Centro, one passive MFD at storey 1: the storey-1 peak drift falls" \
    'py ec.json "assert d[\"reduction_drift_pct\"][0] > 5"'
  "$BIN" building --study thesis --ground "$EC" > study.txt 2>/dev/null
  check_eval "--study thesis prints the table and the reasons" \
    'grep -q "26.98" study.txt && grep -q "58.15" study.txt && grep -q "Why ours differs" study.txt'
  "$BIN" building --study thesis --ground "$EC" --json > study.json 2>/dev/null
  check_eval "--study thesis --json: 11 cases (9 MFD, 2 MR), Table 14 beside ours" \
    'py study.json "c=d[\"cases\"]; assert len(c) == 11; assert c[3][\"thesis_pct\"] == [44.62, 55.03]; assert sum(x[\"damper\"]==\"mr\" for x in c) == 2"'
  check_eval "... the ideal LQR actuator at storey 1 beats the passive MFD (it did not with Q reversed)" \
    'py study.json "a=d[\"active\"]; assert len(a) == 3 and a[0][\"reduction_drift_pct\"][0] > d[\"cases\"][0][\"reduction_drift_pct\"][0] + 2"'
  check_eval "... one actuator held to the 200 kN rating (within 0.5 %)" \
    'py study.json "r=d[\"active_at_rating\"]; assert abs(r[\"peak_force\"] / 2e5 - 1) < 0.005"'
  check_eval "... the record scaled to the thesis's 5 mm target" \
    'py study.json "s=d[\"sensitivity\"]; assert 0.3 < s[\"record_scale_to_5mm\"] < 0.5 and s[\"passive_record_at_5mm_pct\"][0] > d[\"cases\"][0][\"reduction_drift_pct\"][0]"'
  check_eval "... the text ranks the controls and no longer misreads Table 14's labels" \
    'grep -q "The controls ranked per layout" study.txt && ! grep -q "labels the sliding-mode rows" study.txt'
  "$BIN" building --ground "$EC" --convergence --json > conv.json 2>/dev/null
  check_eval "--convergence: every peak within 0.5 % at the default dt" 'py conv.json "assert d[\"converged\"] and d[\"worst_change\"] < 0.005"'
  "$BIN" building --ground "$EC" --control clipped --convergence --json > convc.json 2>/dev/null
  check_eval "... also under clipped control (0.66 % at 2.5 ms: a near tie of the rule; 1.25 ms by default)" \
    'py convc.json "assert d[\"dt\"] == 0.00125 and d[\"converged\"] and d[\"worst_change\"] < 0.005"'
  "$BIN" building --ground "$EC" --damper mr --duration 10 --json > mr.json 2>/dev/null
  check_eval "the MR damper runs at its own step (1.25 ms)" 'py mr.json "assert d[\"dt\"] == 0.00125 and d[\"peak_device_force\"][0] > 1e5"'
else
  echo "skip - ../shared/datasets/ground-motions/elCentro.AT2 absent"
fi

# figures and histories
"$BIN" building --control clipped --storeys 1,3 --plots figs -o hist.csv --quiet > /dev/null 2>&1
for f in drift accel displacement devices energy; do
  check_eval "--plots wrote $f.png" "is_png figs/$f.png"
done
check_eval "-o writes the time histories" \
  '[ "$(head -1 hist.csv | cut -d, -f1-3)" = "time [s],ground accel [m/s2],drift_1 [m]" ] && [ $(wc -l < hist.csv) = 32002 ]' # clipped: 1.25 ms
check_eval "no temporary files left" 'no_leftovers . && no_leftovers figs'

# devices: scale output, several per storey, a fitted set (passive)
"$BIN" scale "$SRC/fits/thesis-table1-13kip.json" --preset thesis-mfd200 -o mfd.json > /dev/null 2>&1
"$BIN" building --device mfd.json --json > s1.json 2>/dev/null
"$BIN" building --device "$MFD" --json > s2.json 2>/dev/null
check_eval "the MFD of 'lugrefit scale --preset thesis-mfd200' = the Table 2 file" \
  'python3 -c "import json; a=json.load(open(\"s1.json\")); b=json.load(open(\"s2.json\")); assert all(abs(x-y) <= 1e-9*abs(y) for x,y in zip(a[\"peak_drift\"], b[\"peak_drift\"]))"'
"$BIN" scale "$SRC/datasets/friction-13kip-hot.params.json" --force 200kN -o mfdth.json > /dev/null 2>&1
"$BIN" building --device mfdth.json --control sliding --json > th.json 2>/dev/null
check_eval "an MFD with an effect (mfd+thermal, from scale) under sliding control" \
  'py th.json "assert d[\"devices\"][0][\"model\"].startswith(\"mfd+thermal\") and d[\"reduction_drift_pct\"][0] > 0"'
"$BIN" building --storeys 1,1 --json > two.json 2>/dev/null
check_eval "--storeys 1,1: two devices at storey 1, sharing the load" \
  'py two.json "f=d[\"peak_device_force\"]; assert len(f) == 2 and abs(f[0]-f[1]) < 1e-6*f[0]; assert d[\"reduction_drift_pct\"][0] > json.load(open(\"def.json\"))[\"reduction_drift_pct\"][0]"'
"$BIN" building --device "$SRC/datasets/friction-13kip.params.json" --json > fit.json 2>/dev/null
check_eval "a fitted lugrefit-params/1 set as a passive device" \
  'py fit.json "assert d[\"peak_device_force\"][0] > 4e4 and d[\"devices\"][0][\"work\"] > 0"'
check_eval "... which cannot be clipped (not voltage-controlled): 64" \
  '[ $(code "$BIN" building --device "$SRC/datasets/friction-13kip.params.json" --control clipped) = 64 ]'
check_eval "the sliding law needs an MFD: --damper mr --control sliding is 64" \
  '[ $(code "$BIN" building --damper mr --control sliding --duration 1) = 64 ] && grep -q "MFD" err.txt'

# a 5-storey building from a file, devices at the top storey, anchored to the ground
cat > five.json <<'J'
{"format": "lugrefit-structure/1", "name": "five storeys",
 "storeys": [{"mass": 2e5, "stiffness": 3e8}, {"mass": 2e5, "stiffness": 2.8e8},
             {"mass": 2e5, "stiffness": 2.5e8}, {"mass": 2e5, "stiffness": 2.2e8},
             {"mass": 1.5e5, "stiffness": 2e8}],
 "damping": {"ratio": 0.02}}
J
"$BIN" building --structure five.json --storeys 5 --control active --json > five.json.out 2>/dev/null
check_eval "a 5-storey file building, an ideal actuator at storey 5" \
  'py five.json.out "assert len(d[\"peak_drift\"]) == 5 and d[\"riccati_residual\"] < 1e-9"'
"$BIN" building --storeys 2 --anchor ground --json > anch.json 2>/dev/null
check_eval "--anchor ground: the device joins floor 2 to the ground" 'py anch.json "assert d[\"devices\"][0][\"lower\"] == 0 and d[\"devices\"][0][\"upper\"] == 2"'

# more devices than the work arrays once held (nd > n^2/2): one storey, six devices
printf '{"format": "lugrefit-structure/1", "storeys": [{"mass": 2e5, "stiffness": 3e8, "damping": 1e6}]}\n' > one.json
"$BIN" building --structure one.json --plots figs1 -o hist1.csv --json > one.out 2>/dev/null
check_eval "a one-storey building with one MFD: runs, figures, histories" \
  'py one.out "assert len(d[\"peak_drift\"]) == 1 and d[\"reduction_drift_pct\"][0] > 0" && is_png figs1/devices.png && [ $(wc -l < hist1.csv) = 16002 ]'
for c in clipped sliding active; do
  check_eval "... and under $c control" '[ $(code "$BIN" building --structure one.json --control '$c' --duration 5) = 0 ]'
done
"$BIN" building --storeys 1,1,2,2,3,3 --control clipped --plots figs6 --json > six.json 2>/dev/null
check_eval "six MFDs, two per storey: runs, the pairs share the load" \
  'py six.json "f=d[\"peak_device_force\"]; assert len(f) == 6 and all(abs(f[i]-f[i+1]) <= 1e-9*f[i] for i in (0,2,4)); assert d[\"energy\"][\"balance\"] < 0.01" && is_png figs6/devices.png'
check_eval "five devices in three storeys (--duration 1)" '[ $(code "$BIN" building --storeys 1,1,2,2,3 --duration 1) = 0 ]'

# a CSV record in g
printf 'time [s],accel [g]\n0,0\n0.5,0.2\n1.0,-0.2\n1.5,0.1\n2.0,0\n' > rec.csv
check_eval "a two-column CSV record in g" '[ $(code "$BIN" building --ground rec.csv --duration 5) = 0 ]'

# the passive voltage: applied and reported, refused above the full voltage
"$BIN" building --voltage 6 > v6.txt 2>/dev/null
check_eval "--voltage 6: the device runs at 6 V and says so" 'grep -q "  6.00$" v6.txt'
check_eval "--voltage 20 (above the MFD's 12 V): 64, naming the full voltage" \
  '[ $(code "$BIN" building --voltage 20) = 64 ] && grep -q "above the full voltage.*12 V" err.txt'
check_eval "--voltage with --control clipped: 64" '[ $(code "$BIN" building --voltage 6 --control clipped) = 64 ]'

# the clipped rule: the thesis's by default, Dyke et al.'s on request
"$BIN" building --control clipped --duration 10 --json > cth.json 2>/dev/null
"$BIN" building --control clipped --clipped-rule dyke --duration 10 --json > cdy.json 2>/dev/null
check_eval "--clipped-rule: thesis by default, dyke on request, and they differ" \
  'py cth.json "assert d[\"clipped_rule\"] == \"thesis\"" && py cdy.json "assert d[\"clipped_rule\"] == \"dyke\" and d[\"peak_drift\"] != json.load(open(\"cth.json\"))[\"peak_drift\"]"'
check_eval "--clipped-rule bogus: 64" '[ $(code "$BIN" building --control clipped --clipped-rule bogus) = 64 ]'
check_eval "--help names both clipped rules" '"$BIN" building --help | grep -q "Dyke"'

# exit codes and messages
check_eval "unknown option: 64" '[ $(code "$BIN" building --bogus) = 64 ]'
check_eval "bad --storeys: 64" '[ $(code "$BIN" building --storeys 1,x) = 64 ]'
check_eval "storey 4 of a 3-storey building: 64" '[ $(code "$BIN" building --storeys 4) = 64 ]'
check_eval "--dt 0.003 without a controller: runs (no control step to divide)" \
  '[ $(code "$BIN" building --dt 0.003 --control none --duration 2) = 0 ] && [ $(code "$BIN" building --dt 0.01 --duration 2) = 0 ]'
"$BIN" building --dt 0.003 --control clipped --duration 2 --json > cdt.json 2>/dev/null
check_eval "--dt 0.003 under clipped control: the control step follows, 6 ms" \
  'py cdt.json "assert abs(d[\"control_dt\"] - 0.006) < 1e-12"'
check_eval "--control-dt not a multiple of --dt: 64, naming both flags" \
  '[ $(code "$BIN" building --dt 0.003 --control-dt 0.005 --control clipped) = 64 ] && grep -q -- "--control-dt.*--dt" err.txt'
check_eval "--control-dt with passive control: 64" '[ $(code "$BIN" building --control-dt 0.005) = 64 ]'
check_eval "missing record: 66" '[ $(code "$BIN" building --ground nope.AT2) = 66 ]'
printf 'x\ny\nUNITS OF G\nNPTS=  3, DT= .01 SEC\n0.1 abc 0.3\n' > bad.AT2
check_eval "bad value in a record: 65" '[ $(code "$BIN" building --ground bad.AT2) = 65 ]'
check_eval "... named by file:line:column" 'grep -q "^lugrefit: bad.AT2:5:5: " err.txt && [ $(wc -l < err.txt) = 1 ]'
printf '{"format": "lugrefit-structure/1", "storeys": [\n' > badst.json
check_eval "malformed structure file: 65 with line:column" \
  '[ $(code "$BIN" building --structure badst.json) = 65 ] && grep -q "badst.json:2:1: " err.txt'
printf '{\n "format": "lugrefit-params/1",\n' > trunc.json
check_eval "a truncated device file: 65 at line 3, column 1 (1-based)" \
  '[ $(code "$BIN" building --device trunc.json) = 65 ] && grep -q "trunc.json:3:1: malformed JSON" err.txt'
check_eval "--seed -1: 64 (no wrap-around)" '[ $(code "$BIN" building --seed -1) = 64 ]'
check_eval "--study thesis with --control or --storeys: 64 (the study runs its own)" \
  '[ $(code "$BIN" building --study thesis --control clipped) = 64 ] && [ $(code "$BIN" building --study thesis --storeys 1,2) = 64 ]'
cp rec.csv same.csv
check_eval "an output that is an input: 73" '[ $(code "$BIN" building --ground same.csv -o same.csv) = 73 ] && grep -q "is an input of this command" err.txt'
check_eval "... the input is untouched" 'cmp -s rec.csv same.csv'
check_eval "--help teaches the controls" '"$BIN" building --help | grep -q "sliding"'
finish
