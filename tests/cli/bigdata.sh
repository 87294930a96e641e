#!/usr/bin/env bash
# End-to-end: a long record in bounded memory (issue 13, item 6).  The
# replay streams the model force in chunks and keeps no velocity array, the
# CSV reader sizes its columns once: the peak resident set grows by at most
# 40 bytes a sample (the data themselves are 24).  Checked on a 10^6-sample
# record (the README has the 10^7 figures); a streamed replay must give the
# bits of the whole-array one (--plot keeps the whole force).
# usage: bigdata.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
WORK=$W
. "$SRC/tests/support/clitest.sh"

P=$SRC/fits/thesis-table1-13kip.json
# peak resident set [KiB] of one run (the children's maximum: one child)
peak() {
  python3 - "$@" <<'PY'
import resource, subprocess, sys
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss if r.returncode == 0 else -1)
PY
}

# 10^6 samples: 1000 s at 1 kHz, the zoh truth (fast to make; the memory does
# not depend on how the force was made)
"$BIN" synth --params "$P" --duration 1000 --rate 1000 --truth-model zoh --noise 200N \
  -o big.csv 2>/dev/null
n=$(grep -vc '^#' big.csv)
check_eval "synth made a 10^6-sample record ($n rows)" '[ "$n" -ge 1000000 ]'
"$BIN" synth --params "$P" --duration 2 --rate 1000 --truth-model zoh --noise 200N \
  -o small.csv 2>/dev/null

# a sanitizer build keeps shadow memory and quarantines frees: no bound there
if ldd "$BIN" | grep -q 'asan'; then
  echo "skip: the peak-memory bound under a sanitizer build"
else
  base=$(peak "$BIN" replay small.csv --params "$P" --json)
  big=$(peak "$BIN" replay big.csv --params "$P" --json)
  bps=$(python3 -c "print(round(($big - $base) * 1024 / $n, 1))")
  check_eval "replay of 10^6 samples: at most 40 bytes a sample above the small-file peak ($bps; $base KiB -> $big KiB)" \
    'python3 -c "import sys; sys.exit(0 if 0 < $bps <= 40 else 1)"'
  big=$(peak "$BIN" replay big.csv --params "$P" -o out.csv)
  bps=$(python3 -c "print(round(($big - $base) * 1024 / $n, 1))")
  check_eval "replay -o of 10^6 samples: at most 40 bytes a sample too ($bps)" \
    'python3 -c "import sys; sys.exit(0 if 0 < $bps <= 40 else 1)"'
fi

# streamed (lean, chunked) against the whole-array path (--plot): the same
# bits, over several chunks of 65536 samples and both between-sample models
"$BIN" synth --params "$P" --duration 150 --rate 1000 --truth-model zoh --noise 200N \
  -o mid.csv 2>/dev/null
for b in smooth linear; do
  "$BIN" replay mid.csv --params "$P" --between $b -o s_$b.csv --json > s_$b.json 2>/dev/null
  "$BIN" replay mid.csv --params "$P" --between $b -o w_$b.csv --plot w_$b.png --json > w_$b.json 2>/dev/null
  check_eval "--between $b: the streamed replay writes the bits of the whole one" \
    '[ -s s_$b.csv ] && cmp -s s_$b.csv w_$b.csv'
  check_eval "--between $b: and the same statistics" \
    '[ "$(sed "s/, \"seconds\".*//" s_$b.json)" = "$(sed "s/, \"seconds\".*//" w_$b.json)" ]'
done
# a window and a smoothing width on the lean history
"$BIN" replay mid.csv --params "$P" --window 10:100 --smooth 0.01 -o s_w.csv 2>/dev/null
"$BIN" replay mid.csv --params "$P" --window 10:100 --smooth 0.01 -o w_w.csv --plot w_w.png 2>/dev/null
check_eval "--window --smooth: streamed = whole" '[ -s s_w.csv ] && cmp -s s_w.csv w_w.csv'

finish
