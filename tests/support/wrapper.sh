# Sourced by the CLI tests once BIN is set: when
# LUGREFIT_TEST_WRAPPER is set, every run of the program goes through it,
#   LUGREFIT_TEST_WRAPPER="valgrind --error-exitcode=9 --leak-check=full \
#       --errors-for-leak-kinds=definite --show-leak-kinds=definite \
#       --suppressions=$PWD/tests/support/valgrind.supp -q" ctest --test-dir build -R cli_
# so a memory error (or a definite leak) turns into exit 9, which the exit
# code checks of the test then report.
if [ -n "${LUGREFIT_TEST_WRAPPER:-}" ]; then
    lf_real_bin=$BIN
    BIN=$(mktemp -d "${TMPDIR:-/tmp}/lugrefit-wrap.XXXXXX")/lugrefit
    printf '#!/bin/sh\nexec %s %s "$@"\n' "$LUGREFIT_TEST_WRAPPER" "$lf_real_bin" > "$BIN"
    chmod +x "$BIN"
fi
