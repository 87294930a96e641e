#!/usr/bin/env bash
# End-to-end: the library's modules (lugrefit/modules.h) — what each command
# maps (the dynamic loader's own record, LD_DEBUG=files), and a clear error,
# not a crash, when a module is missing (LUGREFIT_MODULE_DIR naming an empty
# folder, or a module that is not one).
# usage: modules.sh LUGREFIT_BIN SRC_DIR WORK_DIR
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
"$BIN" synth --params p.json --duration 20 --noise 266N --seed 5 -o t.csv 2>/dev/null
check_eval "synth made the test" '[ -s t.csv ]'

# the shared objects a run maps (needed at start or loaded later), by file
# name; in a sanitizer build without the sanitizers' runtimes and what they
# pull in (libstdc++, libgcc_s, libm)
san=""
if ldd "$BIN" | grep -qE 'libasan|clang_rt\.asan'; then
  # ... and the OpenMP runtime, which a sanitizer build's launcher loads at
  # start-up (tools/CMakeLists.txt)
  san="libasan|libubsan|libclang_rt|libstdc\+\+|libgcc_s|libm\\.|libomp|libgomp"
fi
maps() { LD_DEBUG=files "$@" 2>&1 >/dev/null | sed -n 's/.*file=\([^ ]*\) \[0\];  \(needed\|dynamically loaded\).*/\1/p' | sed 's|.*/||' | sort -u |
         { if [ -n "$san" ]; then grep -vE "^($san)"; else cat; fi; }; }
maps "$BIN" --help > help.txt
check_eval "--help maps libc alone: the launcher, not the library ($(tr '\n' ' ' < help.txt))" \
  '[ "$(cat help.txt)" = libc.so.6 ]'
maps "$BIN" --version > version.txt
check_eval "--version too" '[ "$(cat version.txt)" = libc.so.6 ]'
maps "$BIN" fit --help > fithelp.txt
check_eval "fit --help loads the commands library, no module" \
  'grep -q "^liblugrefit-cli.so" fithelp.txt && grep -q "^liblugrefit.so" fithelp.txt && ! grep -qE "^lugrefit-|glog|plplot" fithelp.txt'
maps "$BIN" replay t.csv --params p.json --quiet > replay.txt
check_eval "replay maps no module, no Ceres, PLplot, NLopt, LAPACK or libstdc++ ($(wc -l < replay.txt) objects)" \
  '! grep -qE "^lugrefit-|glog|plplot|nlopt|lapack|stdc\+\+" replay.txt'
check_eval "... at most 8 objects" '[ "$(wc -l < replay.txt)" -le 8 ]'
maps "$BIN" replay t.csv --params p.json --plot r.png --quiet > replay-plot.txt
check_eval "replay --plot loads lugrefit-plplot.so and PLplot, not Ceres" \
  'grep -q "^lugrefit-plplot.so$" replay-plot.txt && grep -q "^libplplot" replay-plot.txt && ! grep -qE "lugrefit-ceres|glog" replay-plot.txt'
maps "$BIN" fit t.csv --quiet > fit.txt
check_eval "fit loads lugrefit-ceres.so, not PLplot, NLopt or LAPACKE" \
  'grep -q "^lugrefit-ceres.so$" fit.txt && ! grep -qE "plplot|nlopt|lapacke" fit.txt'
maps "$BIN" fit t.csv --method nlopt:LN_BOBYQA --quiet > nlopt.txt
check_eval "fit --method nlopt:... loads lugrefit-nlopt.so, not Ceres" \
  'grep -q "^lugrefit-nlopt.so$" nlopt.txt && ! grep -qE "lugrefit-ceres|glog" nlopt.txt'
maps "$BIN" fit t.csv --method grid --quiet > grid.txt
check_eval "fit --method grid loads no module" '! grep -q "^lugrefit-" grid.txt'
maps "$BIN" building --control clipped --duration 2 --quiet > bld.txt
check_eval "building --control clipped loads lugrefit-lapack.so, not Ceres" \
  'grep -q "^lugrefit-lapack.so$" bld.txt && ! grep -qE "lugrefit-ceres|glog" bld.txt'
d=$(LD_DEBUG=files "$BIN" fit t.csv --quiet 2>&1 >/dev/null | sed -n 's/.*file=\([^ ]*lugrefit-ceres.so\) \[0\].*/\1/p' | head -1)
check_eval "the module comes from lugrefit/ beside the library ($d)" \
  '[ "$(cd "$(dirname "$d")/.." && pwd)" = "$(cd "$(dirname "$BIN")/../lib" && pwd)" ]'

# missing modules: the commands that need one fail with exit 70 and say which
mkdir -p empty
export LUGREFIT_MODULE_DIR=$W/empty
expect_exit 0 "no modules: --help still works" "$BIN" --help
expect_exit 0 "no modules: replay still works" "$BIN" replay t.csv --params p.json --quiet
expect_exit 0 "no modules: fit --method grid still works" "$BIN" fit t.csv --method grid --quiet
expect_exit 70 "no modules: fit fails cleanly" "$BIN" fit t.csv --quiet
check_eval "... naming the module, the loader's reason and the override" \
  'grep -q "lugrefit-ceres.so cannot be loaded" err.txt && grep -q "No such file" err.txt && grep -q LUGREFIT_MODULE_DIR err.txt'
check_eval "... on one line" '[ "$(wc -l < err.txt)" = 1 ]'
expect_exit 70 "no modules: fit --method nlopt:LN_BOBYQA fails cleanly" "$BIN" fit t.csv --method nlopt:LN_BOBYQA --quiet
check_eval "... naming lugrefit-nlopt.so" 'grep -q "lugrefit-nlopt.so" err.txt'
expect_exit 70 "no modules: fit -o writes nothing" "$BIN" fit t.csv -o fit.json --quiet
check_eval "... and leaves no file" '[ ! -e fit.json ] && no_leftovers .'
expect_exit 70 "no modules: replay --plot fails cleanly" "$BIN" replay t.csv --params p.json --plot r2.png --quiet
check_eval "... naming lugrefit-plplot.so, no figure left" 'grep -q "lugrefit-plplot.so" err.txt && [ ! -e r2.png ] && no_leftovers .'
expect_exit 70 "no modules: building --control clipped fails cleanly" "$BIN" building --control clipped --duration 2 --quiet
check_eval "... naming lugrefit-lapack.so" 'grep -q "lugrefit-lapack.so" err.txt'
expect_exit 0 "no modules: the passive building needs none" "$BIN" building --duration 2 --quiet

# a file in a module's place that is not a module: refused with the reason
mkdir -p fake && cp "$(dirname "$d")/lugrefit-plplot.so" fake/lugrefit-ceres.so
export LUGREFIT_MODULE_DIR=$W/fake
expect_exit 70 "a wrong module: fit fails cleanly" "$BIN" fit t.csv --quiet
check_eval "... saying it does not match" 'grep -q "does not match this library" err.txt'
printf 'not an ELF file\n' > fake/lugrefit-nlopt.so
expect_exit 70 "a broken module: fit --method nlopt fails cleanly" "$BIN" fit t.csv --method nlopt:LN_BOBYQA --quiet
check_eval "... with the loader's reason" 'grep -q "lugrefit-nlopt.so cannot be loaded" err.txt'
unset LUGREFIT_MODULE_DIR
finish
