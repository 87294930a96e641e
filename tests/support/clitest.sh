# Shared helpers for the end-to-end scripts in tests/cli/ (sourced, not run).
# Each script sets WORK (its scratch folder) and BIN before sourcing this
# file from WORK, uses the helpers below, and ends with `finish`.
# LUGREFIT_TEST_WRAPPER (tests/support/wrapper.sh) runs the program under
# another command, e.g. valgrind.
. "$(dirname "${BASH_SOURCE[0]}")/wrapper.sh"
pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   - $1"; }
bad() { fail=$((fail + 1)); echo "FAIL - $1"; }
# check "description" command args...   (passes when the command succeeds)
check() {
    local what=$1
    shift
    if "$@"; then ok "$what"; else bad "$what"; fi
}
# check_eval "description" 'shell expression'
check_eval() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }
# expect_exit CODE "description" command args...  (stdout/stderr kept in $WORK)
expect_exit() {
    local want=$1 what=$2 got
    shift 2
    "$@" >"$WORK/out.txt" 2>"$WORK/err.txt"
    got=$?
    if [ "$got" -eq "$want" ]; then
        ok "$what (exit $got)"
    else
        bad "$what: exit $got, expected $want"
        sed 's/^/    stderr: /' "$WORK/err.txt" | head -5
    fi
}
# code command args...: prints the exit code; stderr goes to err.txt (cwd)
code() { "$@" >/dev/null 2>err.txt; echo $?; }
# jget FILE '["key"]': a value from a JSON file
jget() { python3 -c "import json,sys; print(json.load(open('$1'))$2)"; }
is_png() { [ -s "$1" ] && [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ]; }
# nothing temporary or partial left in a folder
no_leftovers() { ! ls -A "$1" | grep -q -E '\.tmp|^partial'; }
# sha256 of a file (to show it was not touched)
sum_of() { sha256sum "$1" | cut -d' ' -f1; }
finish() {
    echo "$pass passed, $fail failed"
    [ "$fail" = 0 ]
    exit $?
}
