#!/usr/bin/env bash
# End-to-end: a user's effect loaded with --plugin (the worked example
# tests/plugin/ripple.c): listed by `effects`, synthesised, fitted back.
# usage: plugin.sh LUGREFIT_BIN SRC_DIR WORK_DIR PLUGIN_SO OTHER_SO MARK_SO
#   PLUGIN_SO: the ripple plugin; OTHER_SO: a shared object that is not a
#   plugin (no lugrefit_plugin_register), e.g. liblugrefit itself; MARK_SO:
#   tests/plugin/constructor.c, whose constructor creates $LF_PLUGIN_MARKER.
set -u
BIN=$1 SRC=$2 W=$3 PLUG=$4 OTHER=$5 MARK=${6:-}
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
. "$SRC/tests/support/wrapper.sh"
pass=0 fail=0
ok() { pass=$((pass + 1)); echo "ok   - $1"; }
bad() { fail=$((fail + 1)); echo "FAIL - $1"; }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }
code() { "$@" >/dev/null 2>err.txt; echo $?; }
: "$SRC"

# the catalogue
"$BIN" effects > all.txt 2>err.txt
check "effects: exit 0" '[ $? = 0 ]'
check "effects: the base model first" '[ "$(head -1 all.txt | cut -d" " -f1)" = lugre ]'
for e in stribeck-shape asymmetry position thermal nonlinear-viscous frictional-lag \
         sensor-delay offset spring inertia sigma1-velocity backlash; do
  check "effects lists $e" 'grep -q "^$e — " all.txt'
done
check "effects: the SPEC order" \
  '[ "$(grep -E "^[a-z0-9-]+ — " all.txt | cut -d" " -f1 | tr "\n" " ")" = "lugre stribeck-shape asymmetry position thermal nonlinear-viscous frictional-lag sensor-delay offset spring inertia sigma1-velocity backlash " ]'
check "effects: no ripple without the plugin" '! grep -q "^ripple" all.txt'
"$BIN" effects --plugin "$PLUG" > plug.txt 2>err.txt
check "effects --plugin: exit 0" '[ $? = 0 ]'
check "effects --plugin lists ripple, marked as a plugin" 'grep -q "^ripple \[plugin\] — " plug.txt'
check "... with its parameters" 'grep -q "ripple_amp" plug.txt && grep -q "ripple_wavelength" plug.txt'
"$BIN" effects --plugin="$PLUG" --json ripple > one.json 2>err.txt
check "effects --json NAME: one effect, valid JSON" \
  'python3 -c "import json; d=json.load(open(\"one.json\")); e=d[\"effects\"]; assert len(e)==1 and e[0][\"name\"]==\"ripple\" and e[0][\"source\"]==\"plugin\"; assert [p[\"name\"] for p in e[0][\"parameters\"]]==[\"ripple_amp\",\"ripple_wavelength\"]; assert d[\"base\"][\"parameters\"][0][\"name\"]==\"sigma0\""'
"$BIN" effects --json > all.json 2>err.txt
check "effects --json: 12 built-in effects with null and typical values" \
  'python3 -c "import json; d=json.load(open(\"all.json\")); e=d[\"effects\"]; assert len(e)==12 and all(x[\"source\"]==\"built-in\" for x in e); assert all(\"null\" in p and \"typical\" in p for x in e for p in x[\"parameters\"])"'
check "effects NAME prints one effect" \
  '[ "$("$BIN" effects thermal | grep -cE "^[a-z0-9-]+ — ")" = 1 ]'
check "effects NAME NAME prints those two" \
  '[ "$("$BIN" effects backlash thermal | grep -E "^[a-z0-9-]+ — " | cut -d" " -f1 | tr "\n" " ")" = "thermal backlash " ]'

# synthesise with the plugin's effect, fit it back
cat > truth.json <<'J'
{"format": "lugrefit-params/1", "model": "lugre+ripple",
 "parameters": {"sigma0": {"value": 1.5762e9, "unit": "N/m"},
  "sigma1": {"value": 2.0e5, "unit": "N.s/m"}, "sigma2": {"value": 1.7513e5, "unit": "N.s/m"},
  "Fc": {"value": 53240, "unit": "N"}, "Fs": {"value": 62275, "unit": "N"},
  "vs": {"value": 0.003048, "unit": "m/s"},
  "ripple_amp": {"value": 0.04, "unit": "1"}, "ripple_wavelength": {"value": 0.002, "unit": "m"}}}
J
"$BIN" synth --plugin "$PLUG" --params truth.json --model lugre+ripple --noise 300N --seed 3 \
  -o d.csv 2>err.txt
check "synth --plugin --model lugre+ripple" '[ $? = 0 ] && [ -s d.csv ] && [ -s d.truth.json ]'
check "... the truth file names the model" \
  'python3 -c "import json; assert json.load(open(\"d.truth.json\"))[\"model\"]==\"lugre+ripple\""'
"$BIN" fit d.csv --plugin "$PLUG" --model lugre+ripple --json > fit.json 2>err.txt
check "fit --plugin --model lugre+ripple: exit 0" '[ $? = 0 ]'
amp=$(python3 -c "import json; print(json.load(open('fit.json'))['parameters']['ripple_amp']['value'])" 2>/dev/null)
check "fit recovers ripple_amp = 0.04 within 10% ($amp)" \
  'python3 -c "import sys; sys.exit(0 if abs($amp/0.04-1) < 0.10 else 1)"'
rms=$(python3 -c "import json; print(json.load(open('fit.json'))['fit']['rms'])" 2>/dev/null)
check "... at the noise floor (rms $rms N vs 300 N)" \
  'python3 -c "import sys; sys.exit(0 if $rms < 1.03*300 else 1)"'
"$BIN" replay d.csv --plugin "$PLUG" --params fit.json --json > r.json 2>err.txt
check "replay --plugin with the fitted set" '[ $? = 0 ]'
check "without the plugin the ripple model is refused" \
  '[ $(code "$BIN" replay d.csv --params fit.json) != 0 ] && grep -q "unknown effect .ripple" err.txt'

# errors
check "--plugin with a missing file: 66" '[ $(code "$BIN" effects --plugin ./nope.so) = 66 ]'
check "... one line naming the file" 'grep -q "^lugrefit: .*nope.so" err.txt && [ $(wc -l < err.txt) = 1 ]'
echo "not a shared object" > fake.so
check "--plugin with a file that is not a shared object: 66" \
  '[ $(code "$BIN" effects --plugin ./fake.so) = 66 ]'
check "--plugin with a shared object without lugrefit_plugin_register: 64" \
  '[ $(code "$BIN" effects --plugin "$OTHER") = 64 ]'
check "... says so" 'grep -q "lugrefit_plugin_register" err.txt'
check "the same plugin twice: 64 (name taken)" \
  '[ $(code "$BIN" effects --plugin "$PLUG" --plugin "$PLUG") = 64 ]'
check "--plugin without a file: 64" '[ $(code "$BIN" effects --plugin) = 64 ]'
check "effects with an unknown name: 64" '[ $(code "$BIN" effects nosuch) = 64 ]'
check "effects with an unknown option: 64" '[ $(code "$BIN" effects --bogus) = 64 ]'
check "effects --help: 0" '[ $(code "$BIN" effects --help) = 0 ]'

# the trust model (README "Files and safety"): a plugin's code runs only
# when --plugin is given and the command does work, never for --help, and
# only the file named is loaded
if [ -n "$MARK" ]; then
  rm -f mark
  LF_PLUGIN_MARKER=$W/mark "$BIN" replay --plugin "$MARK" --help > /dev/null 2>err.txt
  check "--help with a plugin: exit 0" '[ $? = 0 ]'
  check "... and the plugin's constructor did not run" '[ ! -e mark ]'
  LF_PLUGIN_MARKER=$W/mark "$BIN" fit --help --plugin="$MARK" > /dev/null 2>err.txt
  check "--help before --plugin= neither" '[ ! -e mark ]'
  LF_PLUGIN_MARKER=$W/mark "$BIN" effects --plugin "$MARK" > /dev/null 2>err.txt
  check "effects --plugin: the constructor ran (the check above can see it)" '[ -e mark ]'
fi
mkdir -p here && cp "$PLUG" here/ripple.so
check "a plugin named without a slash is taken from the current directory" \
  '[ "$(cd here && code "$BIN" effects --plugin ripple.so ripple)" = 0 ]'
check "a bare name is never searched on the library path (libm.so.6): 66" \
  '[ $(code "$BIN" effects --plugin libm.so.6) = 66 ] && grep -q "libm.so.6: cannot load the plugin: No such file" err.txt'
mkfifo fifo.so
check "a FIFO as a plugin: 66 at once, not a hang" \
  '[ $(code timeout 20 "$BIN" effects --plugin ./fifo.so) = 66 ] && grep -q "not a regular file" err.txt'

echo "# $pass passed, $fail failed"
[ "$fail" = 0 ]
