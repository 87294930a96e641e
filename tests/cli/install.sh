#!/usr/bin/env bash
# The installed package: program, library, headers, CMake config usable by
# another project through find_package(lugrefit).
# usage: install.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
B=$(cd "$(dirname "$BIN")/.." && pwd)
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
WORK=$W
. "$SRC/tests/support/clitest.sh"
# Under LeakSanitizer builds: fontconfig (loaded by the cairo PNG driver)
# keeps its font cache until exit by design; do not count it as a leak.
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' >"$W/lsan.supp"
export LSAN_OPTIONS="suppressions=$W/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

cmake --install "$B" --prefix "$W/prefix" > install.log 2>&1
check_eval "cmake --install succeeds" '[ $? = 0 ]'
check_eval "program installed" '[ -x prefix/bin/lugrefit ]'
check_eval "installed program runs" 'prefix/bin/lugrefit --version | grep -q lugrefit'
check_eval "headers installed" '[ -f prefix/include/lugrefit/replay.h ] && [ -f prefix/include/lugrefit/status.h ]'
check_eval "CMake package installed" 'ls prefix/lib*/cmake/lugrefit/lugrefitConfig.cmake >/dev/null 2>&1 || ls prefix/lib/*/cmake/lugrefit/lugrefitConfig.cmake >/dev/null 2>&1'
check_eval "datasets installed" 'ls prefix/share/lugrefit/datasets/friction-13kip.csv >/dev/null'

# the modules (lugrefit/modules.h): installed beside the library, and the
# installed program loads its own, not the build tree's
LIBD=$(dirname "$(ls prefix/lib*/liblugrefit.so.0 prefix/lib/*/liblugrefit.so.0 2>/dev/null | head -1)")
check_eval "modules installed in LIBDIR/lugrefit ($LIBD)" \
  'for m in ceres nlopt plplot lapack; do [ -f "$LIBD/lugrefit/lugrefit-$m.so" ] || exit 1; done'
check_eval "the commands library installed beside liblugrefit" '[ -f "$LIBD/liblugrefit-cli.so.0" ]'
# the launcher without its commands library: --help works, a command says why not
mkdir -p lonely/bin && cp prefix/bin/lugrefit lonely/bin/
check_eval "a launcher alone still answers --help" 'lonely/bin/lugrefit --help | grep -q "^commands:"'
lonely/bin/lugrefit fit x.csv > lonely.out 2> lonely.err
check_eval "... and a command exits 70 naming the commands library" \
  '[ $? = 70 ] && grep -q "cannot load the commands library liblugrefit-cli.so.0" lonely.err && [ "$(wc -l < lonely.err)" = 1 ]'
D=prefix/share/lugrefit/datasets/friction-13kip.csv
LD_DEBUG=files prefix/bin/lugrefit fit "$D" --plots figs --quiet > fit.txt 2> fit.err
check_eval "the installed program fits with --plots" '[ $? = 0 ] && is_png figs/fit-1-force.png && is_png figs/surface-Fs-vs.png'
# "file=MODULE [0];  dynamically loaded by LIBRARY": both from the install
# (under AddressSanitizer, which intercepts dlopen, the loader is libasan)
loaded() { sed -n "s/.*file=\([^ ]*lugrefit-$2.so\) \[0\];  dynamically loaded by \([^ ]*\) .*/\1 \2/p" "$1" | sed 's# [^ ]*\(libasan\|clang_rt\.asan\)[^ ]*$# ASAN#' | head -1; }
from() { case "$2" in "$1/"*" $1/"*liblugrefit.so.0|"$1/"*" ASAN") true ;; *) false ;; esac; }
l=$(loaded fit.err ceres) lp=$(loaded fit.err plplot)
check_eval "... loading the installed modules through the installed library ($l; $lp)" \
  'from "$W/prefix" "$l" && from "$W/prefix" "$lp"'
cp -a prefix moved
prefix_figs=$(ls figs | wc -l)
LD_DEBUG=files moved/bin/lugrefit fit "$D" --plots figs2 --quiet > fit2.txt 2> fit2.err
l=$(loaded fit2.err ceres)
check_eval "a moved install still works and loads its own modules ($l)" \
  '[ $? = 0 ] && [ "$(ls figs2 | wc -l)" = "$prefix_figs" ] && from "$W/moved" "$l"'

mkdir -p consumer && cat > consumer/CMakeLists.txt <<'C'
cmake_minimum_required(VERSION 3.18)
project(consumer C)
find_package(lugrefit REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE lugrefit::lugrefit)
C
cat > consumer/main.c <<'C'
#include <stdio.h>
#include <lugrefit/model.h>
#include <lugrefit/modules.h>
#include <lugrefit/replay.h>
int main(void)
{
    lf_error err;
    lf_model *m = lf_model_alloc("lugre", &err);
    lf_history *h = lf_history_alloc(3, 1, &err);
    double p[LF_P_NBASE] = {1e8, 0, 0, 100, 120, 1e-3}, F[3];
    int rc;
    h->t[1] = 0.01; h->t[2] = 0.02; h->x[1] = 1e-6; h->x[2] = 2e-6;
    lf_history_difference(h, NULL);
    rc = lf_replay(m, p, h, F, NULL, &err);
    printf("%s %d %.6g module %d\n", lf_version(), rc, F[2], lf_module_check("ceres", &err));
    lf_history_free(h);
    lf_model_free(m);
    return rc;
}
C
cmake -S consumer -B consumer/build -DCMAKE_PREFIX_PATH="$W/prefix" > consumer.log 2>&1 &&
  cmake --build consumer/build >> consumer.log 2>&1
check_eval "a project builds against it with find_package(lugrefit)" '[ $? = 0 ]'
# a sanitizer build of the library needs its runtime loaded first in a
# consumer that was not built with it
pre=""
pre=$(ldd "$BIN" | grep -o '/[^ ]*\(libasan\|clang_rt\.asan\)[^ ]*\.so[^ ]*' | head -1)
out=$(LD_PRELOAD="$pre" ASAN_OPTIONS=detect_leaks=0 \
      LD_LIBRARY_PATH="$W/prefix/lib:$W/prefix/lib/x86_64-linux-gnu" consumer/build/consumer 2>&1)
check_eval "and runs a replay through it ($out)" '[ "${out%% *}" != "" ] && echo "$out" | grep -q " 0 "'
check_eval "... and finds the installed Ceres module" 'echo "$out" | grep -q " module 0$"'
finish
