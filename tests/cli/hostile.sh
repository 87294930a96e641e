#!/usr/bin/env bash
# End-to-end: the findings of issue 13 that are not a file in
# tests/corpus: standard output that cannot be written, inputs that are
# FIFOs or devices, usage errors told from data errors, bounded benchmarks,
# a line of exactly 1 MiB, and the messages' text.
# usage: hostile.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
WORK=$W
. "$SRC/tests/support/clitest.sh"
D=$SRC/tests/corpus/good/data.csv
P=$SRC/tests/corpus/good/params.json

# standard output that cannot be written: 73 with the cause, not 0
for c in "--version" "--help" "effects" "effects --json" "replay --help" \
         "replay $D --params $P --json --quiet" "fit $D --json --quiet"; do
  # shellcheck disable=SC2086
  "$BIN" $c > /dev/full 2> err.txt
  rc=$?
  check_eval "lugrefit $c > /dev/full: 73 (got $rc), the cause on stderr" \
    '[ "$rc" = 73 ] && grep -q "^lugrefit: cannot write to standard output: No space left on device$" err.txt'
done

# inputs that are FIFOs or devices: no hang, a clear answer
mkfifo in.csv
check_eval "a FIFO without a writer as the data: 65 'empty file' at once, no hang" \
  '[ $(code timeout 60 "$BIN" replay in.csv --params "$P") = 65 ] && grep -q "in.csv: empty file" err.txt'
mkfifo in.json
check_eval "a FIFO without a writer as --params: 65, no hang" \
  '[ $(code timeout 60 "$BIN" replay "$D" --params in.json) = 65 ]'
check_eval "a pipe as the data (<(cat ...)): read as a stream" \
  '[ $(code "$BIN" replay <(cat "$D") --params "$P" --json --quiet) = 0 ]'
check_eval "a device as the data: 66 'is a device'" \
  '[ $(code timeout 60 "$BIN" replay /dev/zero --params "$P") = 66 ] && grep -q "/dev/zero: cannot open: is a device" err.txt'
check_eval "a directory as the data: 66" '[ $(code "$BIN" replay . --params "$P") = 66 ]'

# usage errors are 64, data and solver failures are not
check_eval "fit --fix Fc=-1: 64 (was 70)" \
  '[ $(code "$BIN" fit "$D" --fix Fc=-1 --quiet) = 64 ] && grep -q "^lugrefit: --fix: parameter Fc must be positive (got -1 N)$" err.txt'
check_eval "fit --fix vs=nan: 64" '[ $(code "$BIN" fit "$D" --fix vs=nan --quiet) = 64 ]'
check_eval "fit with every parameter held: 64 with the reason (was 'lf_lsq_ceres: bad problem size')" \
  '[ $(code "$BIN" fit "$D" --quiet --fix sigma0=1.5e9 --fix sigma1=2e5 --fix sigma2=1.7e5 --fix Fc=53000 --fix Fs=62000 --fix vs=0.003) = 64 ] && grep -q "every parameter of lugre is held" err.txt'
head -4 "$D" > short.csv
check_eval "fit of 3 samples: 65 (data), not 64" \
  '[ $(code "$BIN" fit short.csv --quiet) = 65 ] && grep -q "3 samples cannot determine 6 parameters" err.txt'
check_eval "bench --sets 1e11: 64, bounded" \
  '[ $(code "$BIN" bench --sets 100000000000) = 64 ] && grep -q "sets from 1 to 4096" err.txt'
check_eval "bench --samples 1e9: 64" '[ $(code "$BIN" bench --samples 1000000000) = 64 ]'
check_eval "bench --samples 1e6 --repeats 10000: 64 (a minute of work at most)" \
  '[ $(code "$BIN" bench --samples 1000000 --repeats 10000) = 64 ] && grep -q "about a minute of work" err.txt'

# a line of exactly 1 MiB is a line; one byte more is too long
python3 - <<'PY'
hdr = "time [s],stroke [in],force [kip]\n"
for name, n in (("mib.csv", 1 << 20), ("mib1.csv", (1 << 20) + 1)):
    with open(name, "w") as f:
        f.write(hdr + "0,0," + "0" * (n - 4) + "\n" + "".join("%.3f,%.6f,1\n" % (0.005 * i, 1e-4 * i) for i in range(1, 40)))
PY
check_eval "a line of exactly 1 MiB: read (was 'a quoted field ... not closed')" \
  '[ $(code "$BIN" replay mib.csv --params "$P" --quiet) = 0 ]'
check_eval "a line of 1 MiB + 1 byte: 65 'line is longer than 1048576 bytes'" \
  '[ $(code "$BIN" replay mib1.csv --params "$P" --quiet) = 65 ] && grep -q "mib1.csv:2: line is longer than 1048576 bytes" err.txt'

# messages: one line, the command line's text escaped, no internal names
check_eval "an unknown command with an escape sequence: echoed escaped" \
  '[ $(code "$BIN" "$(printf "fo\033[2Jo")") = 64 ] && grep -qF "unknown command '"'"'fo\x1b[2Jo'"'"'" err.txt'
check_eval "an unknown option with a newline: one line" \
  '[ $(code "$BIN" replay "$D" --params "$P" "$(printf -- "--x\nlugrefit: ok")") = 64 ] && [ $(wc -l < err.txt) = 1 ]'
# a message may name a function only when it is public API (lib/include)
internal=""
for f in $(grep -rhoE '"lf_[a-z0-9_]+:' "$SRC/lib" | sort -u | tr -d '":'); do
  grep -q "\b$f(" "$SRC"/lib/include/lugrefit/*.h || internal+=" $f"
done
check_eval "no internal function name in the library's messages (${internal:-none})" '[ -z "$internal" ]'
check_eval "no 'lf_lsq_' in any message" '! grep -rqE "\"lf_lsq_[a-z]+:" "$SRC/lib"'

finish
