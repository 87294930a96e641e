#!/usr/bin/env bash
# End-to-end checks of `lugrefit export`: every code export is built and run
# and must reproduce `lugrefit replay` on a shipped test to 1e-9 of the peak
# force, for the base model and for models with stateful effects (thermal;
# backlash + frictional lag + asymmetry): the C header (cc), the MATLAB
# function (GNU Octave), the FMU (the suite's FMI host) and the OpenSees
# material (compiled against the stand-in of OpenSees v3.7.1's interface and
# driven through a zeroLength element's calls).  Also the parameter formats
# and the refusals.
# usage: bash export.sh LUGREFIT_BIN SRC_DIR WORK_DIR FMI_HOST OPENSEES_DRIVER
set -u

BIN=${1:?usage: export.sh LUGREFIT_BIN SRC_DIR WORK_DIR FMI_HOST OPENSEES_DRIVER}
SRC=${2:?}
WORK=${3:?}
HOST=${4:?}
OSDRV=${5:?}
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
mkdir -p "$WORK" || exit 1
WORK=$(cd "$WORK" && pwd)/run
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
. "$SRC/tests/support/clitest.sh"
cd "$WORK" || exit 1
CC=${CC:-cc}
CXX=${CXX:-c++}
STANDIN=$SRC/tests/export/opensees-standin
# The exports carry the exact-ZOH step, i.e. `replay --between linear`; a
# replay without --between (before SPEC 2's flag exists) is that step.
BETWEEN=()
if "$BIN" replay --help 2>&1 | grep -q -- '--between'; then
    BETWEEN=(--between linear)
fi

# the stateful case: backlash, frictional lag and asymmetry on the 13-kip test
python3 - "$SRC/fits/friction-13kip.json" >bl.json <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
d['model'] = 'lugre+backlash+frictional-lag+asymmetry'
d['parameters'].update({'gap': {'value': 5e-5, 'unit': 'm'},
                        'tau_lag': {'value': 0.02, 'unit': 's'},
                        'asym': {'value': -0.04, 'unit': '1'}})
for k in ('fit', 'data'):
    d.pop(k, None)
print(json.dumps(d, indent=1))
EOF

run_case() { # name data params
    local name=$1 data=$2 params=$3 up args
    up=$(echo "$name" | tr a-z A-Z)
    mkdir -p "$name" && cd "$name" || return
    "$BIN" replay "$data" --params "$params" "${BETWEEN[@]}" -o ref.csv --quiet >/dev/null 2>&1
    check "$name: the reference replay" test -s ref.csv

    # C
    expect_exit 0 "$name: export c" "$BIN" export "$params" --format c -o "$name.h"
    check "$name: the C header compiles as C99 with -Wall -Wextra -pedantic -Werror" \
        "$CC" -std=c99 -O2 -Wall -Wextra -pedantic -Werror -I. -I"$SRC/tests/export" \
        -DEXPORT_NAME="$name" "-DEXPORT_HEADER=\"$name.h\"" "-D${up}_IMPLEMENTATION" \
        "$SRC/tests/export/c_driver.c" -o c_driver -lm
    check "$name: ... and as C++" "$CXX" -x c++ -std=c++11 -Wall -Wextra -Werror -fsyntax-only \
        "-D${up}_IMPLEMENTATION" "$name.h"
    check "$name: the C export reproduces the replay (1e-9 of the peak)" \
        ./c_driver "$data" ref.csv
    ./c_driver "$data" ref.csv | sed 's/^/    /'

    # MATLAB, in GNU Octave
    expect_exit 0 "$name: export matlab" "$BIN" export "$params" --format matlab -o "$name.m"
    # the rows start after the '#' comment lines and the column header
    skip=$(awk '!/^#/ {print NR; exit}' "$data")
    cat >run_octave.m <<EOF
d = dlmread('$data', ',', $skip, 0);
t = d(:,1); x = d(:,2) * 0.0254;
r = dlmread('ref.csv', ',', 1, 0);
[F, z] = $name(t, x);
p = $name();
e = max(abs(F - r(:,5))) / max(abs(r(:,5)));
printf('    MATLAB export in GNU Octave: max |F - replay| / peak = %.3g (%d samples)\n', e, numel(t));
if e > 1e-9 || ~isstruct(p) || ~(p.sigma0 > 0), error('lugrefit:export', 'the MATLAB export differs'); end
EOF
    if command -v octave-cli >/dev/null 2>&1; then
        check "$name: the MATLAB export runs in Octave and reproduces the replay (1e-9)" \
            octave-cli --no-gui --norc --quiet run_octave.m
    else
        bad "$name: octave-cli is not installed (bash .ci/install-deps installs it)"
    fi

    # FMU, through the suite's FMI host
    expect_exit 0 "$name: export fmu" "$BIN" export "$params" --format fmu -o "$name.fmu"
    rm -rf fmu && mkdir fmu
    check "$name: the FMU is a valid zip" python3 -m zipfile -t "$name.fmu"
    (cd fmu && python3 -m zipfile -e "../$name.fmu" .)
    check "$name: the FMU's binary does not need liblugrefit" \
        bash -c "! readelf -d fmu/binaries/linux64/$name.so | grep NEEDED | grep -q lugrefit"
    check "$name: ... nor a glibc newer than 2.17 (RHEL 8 has 2.28; exp/log/pow@GLIBC_2.29 avoided)" \
        bash -c "v=\$(readelf -V --wide fmu/binaries/linux64/$name.so | grep -o 'GLIBC_[0-9.]*' | sed 's/GLIBC_//' | sort -V | tail -1); echo \"    newest glibc symbol version: \$v\"; [ \"\$(printf '%s\n' \"\$v\" 2.17 | sort -V | tail -1)\" = 2.17 ]"
    check "$name: modelDescription.xml: FMI 2.0 CS, v in, F out, parameters with SI units" \
        python3 - fmu/modelDescription.xml "$name" "$params" <<'EOF'
import json, sys, xml.etree.ElementTree as ET
r = ET.parse(sys.argv[1]).getroot()
assert r.get('fmiVersion') == '2.0'
assert r.find('CoSimulation').get('modelIdentifier') == sys.argv[2]
units = {u.get('name'): u.find('BaseUnit') for u in r.find('UnitDefinitions')}
v = {s.get('name'): s for s in r.find('ModelVariables')}
assert v['v'].get('causality') == 'input' and v['v'].find('Real').get('unit') == 'm/s'
assert v['F'].get('causality') == 'output' and v['F'].find('Real').get('unit') == 'N'
p = json.load(open(sys.argv[3]))['parameters']
for name, val in p.items():
    s = v[name]
    assert s.get('causality') == 'parameter', name
    re = s.find('Real')
    assert float(re.get('start')) == val['value'], name
    if val['unit'] != '1':
        assert re.get('unit') == val['unit'] and units[val['unit']] is not None, name
EOF
    check "$name: the FMU reproduces the replay through the FMI host (1e-9)" \
        "$HOST" "$PWD/fmu" "$name" "$data" ref.csv
    "$HOST" "$PWD/fmu" "$name" "$data" ref.csv 2>/dev/null | sed 's/^/    /'

    # OpenSees, through the stand-in
    expect_exit 0 "$name: export opensees" "$BIN" export "$params" --format opensees -o os
    check "$name: LuGre.cpp compiles against the stand-in with BUILD.txt's -std=c++17 (-Wall -Wextra -Werror)" \
        "$CXX" -std=c++17 -O2 -Wall -Wextra -Werror -fPIC -shared os/LuGre.cpp -I"$STANDIN" \
        -o os/LuGre.so
    check "$name: BUILD.txt: -std=c++17, LD_LIBRARY_PATH, no OpenSeesSP/MP" \
        bash -c "grep -q -- '-std=c++17' os/BUILD.txt && grep -q 'LD_LIBRARY_PATH=\.' os/BUILD.txt && grep -q OpenSeesMP os/BUILD.txt && grep -q 'LD_LIBRARY_PATH=\. OpenSees example.tcl' os/example.tcl"
    args=$(grep '^uniaxialMaterial LuGre' os/example.tcl | cut -d' ' -f3-)
    check "$name: example.tcl has a zeroLength element" grep -q '^element zeroLength' os/example.tcl
    if command -v tclsh >/dev/null 2>&1; then
        # the script's Tcl, with OpenSees's commands stubbed: it must run, and
        # impose 2001 displacement values on the element
        # The stub also counts the equations the constraints handler leaves,
        # as OpenSees's handlers do (TransformationConstraintHandler::handle
        # and PlainHandler drop every sp-constrained degree of freedom,
        # Penalty and Lagrange keep them): none would make OpenSees call its
        # band solver with size 0 (LAPACK "DGBSV parameter number 9").
        cat >stub.tcl <<'EOF'
foreach c {wipe uniaxialMaterial element recorder numberer system test algorithm
           integrator analysis} { proc $c args {} }
set ::ndf 1; set ::nodes {}; set ::nsp 0; set ::handler Plain
proc model args { set i [lsearch $args -ndf]; if {$i >= 0} { set ::ndf [lindex $args [expr {$i + 1}]] } }
proc node {tag args} { lappend ::nodes $tag }
proc fix {tag args} { foreach f $args { if {$f} { incr ::nsp } } }
proc sp args { incr ::nsp }
proc constraints {type args} { set ::handler $type }
proc timeSeries args { set ::nvals [llength [lindex $args end]] }
proc pattern {type tag series body} { uplevel #0 $body }
proc analyze args {
    set dofs [expr {[llength $::nodes] * $::ndf}]
    switch -- $::handler {
        Penalty - Lagrange { set neq $dofs }
        Transformation - Plain { set neq [expr {$dofs - $::nsp}] }
        default { error "unknown constraints handler $::handler" }
    }
    if {$neq < 1} { error "constraints $::handler leaves $neq equations ($dofs dofs, $::nsp sp-constrained)" }
}
source [lindex $argv 0]
if {$::nvals != 2001} { error "timeSeries has $::nvals values" }
EOF
        check "$name: example.tcl is valid Tcl and its constraints handler leaves equations (OpenSees commands stubbed)" \
            tclsh stub.tcl os/example.tcl
        sed 's/^constraints .*/constraints Transformation/' os/example.tcl >transformation.tcl
        check "$name: ... the stub refuses constraints Transformation there (the reviewed bug)" \
            bash -c "! tclsh stub.tcl transformation.tcl 2>/dev/null"
    fi
    # shellcheck disable=SC2086
    check "$name: the OpenSees material reproduces the replay (1e-9)" \
        "$OSDRV" os/LuGre.so "$data" ref.csv $args
    # shellcheck disable=SC2086
    "$OSDRV" os/LuGre.so "$data" ref.csv $args 2>/dev/null | sed 's/^/    /'
    # shellcheck disable=SC2086
    check "$name: ... solved as example.tcl's analysis does (its Penalty, Newton, NormDispIncr 1e-12): 1e-9" \
        "$OSDRV" os/LuGre.so "$data" ref.csv --penalty "$(sed -n 's/^constraints Penalty \([^ ]*\) .*/\1/p' os/example.tcl)" $args
    # shellcheck disable=SC2086
    "$OSDRV" os/LuGre.so "$data" ref.csv --penalty 1e20 $args 2>/dev/null | sed 's/^/    /'
    # shellcheck disable=SC2086
    check "$name: ... and with -velocity rate fed the step velocity" \
        "$OSDRV" os/LuGre.so "$data" ref.csv ${args/-velocity difference/-velocity rate}

    # SSP parameter values: the FMU's names, units with SI exponents
    expect_exit 0 "$name: export ssv" "$BIN" export "$params" --format ssv -o "$name.ssv"
    check "$name: the .ssv names are the FMU's parameters, with SI units" \
        python3 - "$name.ssv" fmu/modelDescription.xml <<'EOF'
import sys, xml.etree.ElementTree as ET
ns = {'ssv': 'http://ssp-standard.org/SSP1/SystemStructureParameterValues',
      'ssc': 'http://ssp-standard.org/SSP1/SystemStructureCommon'}
s = ET.parse(sys.argv[1]).getroot()
names = {p.get('name') for p in s.find('ssv:Parameters', ns)}
units = {u.get('name') for u in s.find('ssv:Units', ns)}
for p in s.find('ssv:Parameters', ns):
    u = p.find('ssv:Real', ns).get('unit')
    assert u is None or u in units, u
m = ET.parse(sys.argv[2]).getroot()
fmu = {v.get('name') for v in m.find('ModelVariables') if v.get('causality') == 'parameter'}
assert names == fmu - {'x0'}, (names, fmu)
EOF
    expect_exit 0 "$name: export csv" "$BIN" export "$params" --format csv -o "$name.csv"
    check "$name: csv is name,value,unit" grep -q '^sigma0,' "$name.csv"
    check "$name: csv and example.tcl write each number as the shortest decimal that reads back" \
        python3 - "$name.csv" os/example.tcl "$params" <<'EOF'
import json, sys
def shortest(x):
    for p in (15, 16, 17):
        t = '%.*g' % (p, x)
        if float(t) == x:
            return t
P = json.load(open(sys.argv[3]))['parameters']
rows = [l.strip().split(',') for l in open(sys.argv[1]) if not l.startswith('#')][1:]
for n, v, u in rows:
    assert v == shortest(float(v)) and float(v) == P[n]['value'], (n, v)
tcl = [l.split() for l in open(sys.argv[2]) if l.startswith('uniaxialMaterial LuGre')][0]
def number(w):
    try:
        return float(w) == float(w)
    except ValueError:
        return False
nums = [w for w in tcl[3:] if number(w)]
assert len(nums) >= 6 and all(w == shortest(float(w)) for w in nums), nums
EOF
    check "$name: the .m labels every parameter with its SI unit (unused effects too)" \
        bash -c "grep -q \"'fade', .*% 1/J\" $name.m && grep -q \"'gap', .*% m\$\" $name.m && ! grep -q \"% 1\$\" <(grep -v -e \"'delta'\" -e \"'asym'\" -e \"'alpha'\" $name.m | grep \"^  '\")"
    expect_exit 0 "$name: export json" "$BIN" export "$params" --format json -o again.json
    "$BIN" replay "$data" --params again.json "${BETWEEN[@]}" -o ref2.csv --quiet >/dev/null 2>&1
    check "$name: the json export replays identically" cmp -s ref.csv ref2.csv
    cd ..
}

run_case lugre13k "$SRC/datasets/friction-13kip.csv" "$SRC/fits/friction-13kip.json"
run_case hot13k "$SRC/datasets/friction-13kip-hot.csv" "$SRC/datasets/friction-13kip-hot.params.json"
run_case backlash13k "$SRC/datasets/friction-13kip.csv" "$WORK/bl.json"

# ---- refusals
python3 - "$SRC/fits/friction-13kip.json" >delay.json <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
d['model'] = 'lugre+sensor-delay'
d['parameters']['delay'] = {'value': 0.004, 'unit': 's'}
print(json.dumps(d))
EOF
expect_exit 64 "an FMU of a model with sensor-delay is refused" "$BIN" export delay.json --format fmu -o d.fmu
check_eval "... with the reason" 'grep -q "sensor-delay.*cannot be stepped inside a simulator" err.txt'
expect_exit 64 "an OpenSees material with sensor-delay is refused" "$BIN" export delay.json --format opensees -o dos
check_eval "... with the reason" 'grep -q "whole force" err.txt'
check_eval "nothing was written for them" '[ ! -e d.fmu ] && [ ! -e dos ]'
expect_exit 64 "an MFD device in a code format is refused" "$BIN" export "$SRC/fits/thesis-table2-mfd200.json" --format c -o m.h
expect_exit 0 "... its parameters go to ssv" "$BIN" export "$SRC/fits/thesis-table2-mfd200.json" --format ssv -o m.ssv
expect_exit 64 "a name that is not a C identifier" "$BIN" export "$SRC/fits/friction-13kip.json" --format c -o 1x.h
expect_exit 64 "matlab needs NAME.m" "$BIN" export "$SRC/fits/friction-13kip.json" --format matlab -o a.txt
check_eval "... and says so" 'grep -q "NAME.m" err.txt'
expect_exit 64 "a MATLAB keyword is no function name" "$BIN" export "$SRC/fits/friction-13kip.json" --format matlab -o end.m
expect_exit 64 "a MATLAB name starts with a letter" "$BIN" export "$SRC/fits/friction-13kip.json" --format matlab -o _x.m
expect_exit 64 "a MATLAB name has at most 63 characters" "$BIN" export "$SRC/fits/friction-13kip.json" --format matlab -o "$(printf 'a%.0s' $(seq 64)).m"
expect_exit 64 "c needs NAME.h" "$BIN" export "$SRC/fits/friction-13kip.json" --format c -o x.c
expect_exit 64 "fmu needs NAME.fmu" "$BIN" export "$SRC/fits/friction-13kip.json" --format fmu -o x.zip
check_eval "nothing was written for them" '[ ! -e a.txt ] && [ ! -e end.m ] && [ ! -e x.c ] && [ ! -e x.zip ]'
expect_exit 0 "an mfd device's ssv" "$BIN" export "$SRC/fits/thesis-table2-mfd200.json" --format ssv -o mfd.ssv
check_eval "... does not claim FMU names" '! grep -q "those of the FMU" mfd.ssv && grep -q "those of the device file" mfd.ssv'
expect_exit 66 "a missing parameter file" "$BIN" export nothere.json --format csv -o n.csv
check_eval "... says why (errno)" 'grep -q "nothere.json: .*No such file or directory" err.txt'
printf '{"format": "lugrefit-params/1",\n"model": }\n' >bad2.json
expect_exit 65 "malformed JSON" "$BIN" export bad2.json --format csv -o n.csv
check_eval "... at a 1-based line:column" 'grep -q "bad2.json:2:[1-9]" err.txt'

mkdir -p osin && cp "$SRC/fits/friction-13kip.json" osin/BUILD.txt
expect_exit 73 "an opensees folder holding the input as one of its files" "$BIN" export osin/BUILD.txt --format opensees -o osin
check_eval "... the input is untouched" 'cmp -s osin/BUILD.txt "$SRC/fits/friction-13kip.json" && [ ! -e osin/LuGre.cpp ]'
expect_exit 64 "an unknown format" "$BIN" export "$SRC/fits/friction-13kip.json" --format exe
check_eval "nothing half-written" 'no_leftovers .'
finish
