#!/usr/bin/env bash
# End-to-end: what an output flag may do to the path it is given (issue 13,
# README "Files and safety").  Every output flag of every command is tried
# on a device node (as root: a node made here with mknod), a FIFO with and
# without a reader, a symbolic link, an input of the same command, a file
# with a mode of its own, a full device, a file-size limit; then signals
# and the leftovers of a killed run.
# usage: outputs.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
rm -rf "$W" && mkdir -p "$W" && cd "$W" || exit 1
WORK=$W
# fontconfig (through the cairo PNG driver) keeps its cache until exit
printf 'leak:libfontconfig\nleak:libcairo\nleak:libpango\n' > "$W/lsan.supp"
export LSAN_OPTIONS="suppressions=$W/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
. "$SRC/tests/support/clitest.sh"

cp "$SRC/tests/corpus/good/params.json" p.json
"$BIN" synth --params p.json --duration 6 --noise 300N --seed 5 -o d.csv 2>/dev/null
# and one with a force offset, so that diagnose has something to write
python3 -c "
import json; d = json.load(open('p.json')); d['model'] = 'lugre+offset'
d['parameters']['F0'] = {'value': 3000, 'unit': 'N'}; json.dump(d, open('po.json', 'w'))"
"$BIN" synth --params po.json --duration 6 --noise 300N --seed 5 -o dd.csv 2>/dev/null
check_eval "two small tests to work on" '[ -s d.csv ] && [ -s dd.csv ]'
# the device commands' inputs: an MFD (and the same file without an
# extension, for loops --plot, which takes only .png or no extension), a
# ground motion
"$BIN" scale p.json --force-scale 1 -o m.json --quiet 2>/dev/null
cp m.json mdev
cp "$SRC/tests/corpus/ground/good.csv" g.csv
check_eval "a device file and a ground motion to work on" '[ -s m.json ] && [ -s g.csv ]'
root=0
[ "$(id -u)" = 0 ] && root=1

# NAME|COMMAND with @ for the output path|an input of the same command
cases=(
  "replay -o|replay d.csv --params p.json -o @|d.csv"
  "replay --plot|replay d.csv --params p.json --plot @|p.json"
  "surface -o|surface d.csv --params p.json --vary Fc=4e4:6e4:3 -o @|d.csv"
  "surface --plot|surface d.csv --params p.json --vary Fc=4e4:6e4:3 --plot @|p.json"
  "fit -o|fit d.csv -o @|d.csv"
  "fit --report|fit d.csv --report @|d.csv"
  "diagnose -o|diagnose dd.csv --params p.json --candidates offset -o @|p.json"
  "synth -o|synth --params p.json --duration 1 -o @|p.json"
  "scale -o|scale p.json --force-scale 1 -o @|p.json"
  "loops -o|loops mdev --cycles 3 -o @|mdev"
  "loops --plot|loops mdev --cycles 3 --plot @|mdev"
  "export -o (json)|export m.json --format json -o @|m.json"
  "export -o (csv)|export m.json --format csv -o @|m.json"
  "building -o|building --ground g.csv --duration 0.5 -o @|g.csv"
)
run_case() { # template path -> runs it, output in out.txt/err.txt, echoes the exit code
  local cmd=${1//@/$2}
  # shellcheck disable=SC2086
  timeout 600 "$BIN" $cmd --quiet > out.txt 2> err.txt
  echo $?
}

for c in "${cases[@]}"; do
  IFS='|' read -r name tmpl input <<< "$c"
  rm -rf case && mkdir case
  # a device node
  if [ $root = 1 ] && mknod case/node c 1 3 2>/dev/null; then
    rc=$(run_case "$tmpl" case/node)
    check_eval "$name on a device node (root): written into (exit $rc), still a device" \
      '[ "$rc" = 0 ] && [ -c case/node ]'
  else
    rc=$(run_case "$tmpl" /dev/null)
    check_eval "$name on /dev/null: written into (exit $rc), still a device" \
      '[ "$rc" = 0 ] && [ -c /dev/null ]'
  fi
  # a FIFO without a reader: refused at once, no waiting
  mkfifo case/fifo
  rc=$(run_case "$tmpl" case/fifo)
  check_eval "$name on a FIFO without a reader: 73 at once, still a FIFO" \
    '[ "$rc" = 73 ] && [ -p case/fifo ] && grep -q "has no reader" err.txt'
  # a FIFO with a reader: written into
  cat case/fifo > case/fifo.got &
  reader=$!
  sleep 0.2
  rc=$(run_case "$tmpl" case/fifo)
  for _ in $(seq 1 100); do kill -0 $reader 2>/dev/null || break; sleep 0.05; done
  kill $reader 2>/dev/null # a run that never opened the FIFO leaves the reader waiting
  wait $reader 2>/dev/null
  check_eval "$name on a FIFO with a reader: written into (exit $rc), still a FIFO" \
    '[ "$rc" = 0 ] && [ -p case/fifo ] && [ -s case/fifo.got ]'
  # a symbolic link to a file: the file is replaced, the link stays
  echo old > case/target
  ln -s target case/link
  rc=$(run_case "$tmpl" case/link)
  check_eval "$name on a symbolic link: followed (exit $rc), still a link, target rewritten" \
    '[ "$rc" = 0 ] && [ -L case/link ] && [ -s case/target ] && ! grep -qx old case/target'
  # a dangling link: refused, left as it is
  ln -s nowhere case/dangling
  rc=$(run_case "$tmpl" case/dangling)
  check_eval "$name on a dangling link: 73, still a link" '[ "$rc" = 73 ] && [ -L case/dangling ]'
  # an input of the same command (directly, and through a link)
  before=$(sum_of "$input")
  rc=$(run_case "$tmpl" "$input")
  check_eval "$name over its own input $input: 73, input untouched" \
    '[ "$rc" = 73 ] && [ "$(sum_of "$input")" = "$before" ] && grep -q "is an input of this command" err.txt'
  ln -s "../$input" case/to-input
  rc=$(run_case "$tmpl" case/to-input)
  check_eval "$name over a link to its input: 73, input untouched" \
    '[ "$rc" = 73 ] && [ "$(sum_of "$input")" = "$before" ]'
  # a mode of its own is kept; a new file follows the umask
  echo old > case/mine && chmod 0604 case/mine
  rc=$(run_case "$tmpl" case/mine)
  check_eval "$name over a file of mode 0604: replaced (exit $rc), mode kept" \
    '[ "$rc" = 0 ] && [ "$(stat -c %a case/mine)" = 604 ]'
  rc=$( (umask 0077; run_case "$tmpl" case/new) )
  check_eval "$name to a new file under umask 077: mode 600" \
    '[ "$rc" = 0 ] && [ "$(stat -c %a case/new)" = 600 ]'
  # a full device: 73 with the cause and the name
  rc=$(run_case "$tmpl" /dev/full)
  check_eval "$name on /dev/full: 73, 'No space left on device' and the name" \
    '[ "$rc" = 73 ] && grep -q "^lugrefit: /dev/full: cannot write the output: No space left on device" err.txt'
  check_eval "$name: nothing temporary left" 'no_leftovers case && no_leftovers .'
done

# the directories of --plots: their files obey the same rules
rm -rf figs && mkdir figs && mkfifo figs/fit-1-force.png
rc=$(run_case "fit d.csv --plots @" figs)
check_eval "fit --plots DIR with a FIFO in the figure's place: 73, still a FIFO" \
  '[ "$rc" = 73 ] && [ -p figs/fit-1-force.png ]'
rm -rf figs && mkdir figs && echo old > keep.png && ln -s ../keep.png figs/fit-1-force.png
rc=$(run_case "fit d.csv --plots @" figs)
check_eval "fit --plots DIR with a link in the figure's place: followed, still a link" \
  '[ "$rc" = 0 ] && [ -L figs/fit-1-force.png ] && is_png keep.png'
rm -rf dfigs && mkdir dfigs && ln -s ../d.csv dfigs/diagnose-residual-time.png
before=$(sum_of d.csv)
rc=$(run_case "diagnose d.csv --params p.json --candidates offset --plots @" dfigs)
check_eval "diagnose --plots DIR with a figure linked to the input: 73, input untouched" \
  '[ "$rc" = 73 ] && [ "$(sum_of d.csv)" = "$before" ]'
# building --plots DIR: the same rules for its figures
rm -rf bfigs && mkdir bfigs && ln -s ../g.csv bfigs/drift.png
before=$(sum_of g.csv)
rc=$(run_case "building --ground g.csv --duration 0.5 --plots @" bfigs)
check_eval "building --plots DIR with a figure linked to the ground motion: 73, input untouched" \
  '[ "$rc" = 73 ] && [ "$(sum_of g.csv)" = "$before" ]'
rm -rf bfigs && mkdir bfigs && mkfifo bfigs/accel.png
rc=$(run_case "building --ground g.csv --duration 0.5 --plots @" bfigs)
check_eval "building --plots DIR with a FIFO without a reader in a figure's place: 73, still a FIFO" \
  '[ "$rc" = 73 ] && [ -p bfigs/accel.png ] && no_leftovers bfigs'
# building: every input is protected, the device file and the structure too
cp "$SRC/tests/corpus/structure/good-shear.json" st.json
for inp in m.json st.json; do
  before=$(sum_of $inp)
  rc=$(run_case "building --ground g.csv --structure st.json --device m.json --duration 0.5 -o @" $inp)
  check_eval "building -o over its input $inp: 73, untouched" \
    '[ "$rc" = 73 ] && [ "$(sum_of $inp)" = "$before" ] && grep -q "is an input of this command" err.txt'
done
# the code exports are named NAME.h / NAME.m / NAME.fmu: links, FIFOs and
# inputs under such names
echo old > target.h && ln -sf target.h link.h
rc=$(run_case "export p.json --format c -o @" link.h)
check_eval "export --format c to a link: followed (exit $rc), still a link, the header written" \
  '[ "$rc" = 0 ] && [ -L link.h ] && grep -q LINK_IMPLEMENTATION target.h'
cp p.json pin.h
before=$(sum_of pin.h)
rc=$(run_case "export pin.h --format c -o @" pin.h)
check_eval "export --format c over its own input: 73, untouched" \
  '[ "$rc" = 73 ] && [ "$(sum_of pin.h)" = "$before" ]'
rm -f lf.fmu && mkfifo lf.fmu
cat lf.fmu > fmu.got &
reader=$!
sleep 0.2
rc=$(run_case "export p.json --format fmu -o @" lf.fmu)
wait $reader 2>/dev/null
check_eval "export --format fmu into a FIFO with a reader: a whole zip (exit $rc), still a FIFO" \
  '[ "$rc" = 0 ] && [ -p lf.fmu ] && python3 -c "import zipfile,sys; z = zipfile.ZipFile(sys.argv[1]); assert z.testzip() is None and \"modelDescription.xml\" in z.namelist()" fmu.got'
rm -rf osd && mkdir osd && cp p.json pos.json && ln -s ../pos.json osd/LuGre.cpp
before=$(sum_of pos.json)
rc=$(run_case "export pos.json --format opensees -o @" osd)
check_eval "export --format opensees with DIR/LuGre.cpp linked to the input: 73, input untouched, nothing written" \
  '[ "$rc" = 73 ] && [ "$(sum_of pos.json)" = "$before" ] && [ ! -e osd/example.tcl ]'
# synth writes OUT.truth.json too
echo keep > s.truth.json && ln -sf s.truth.json l.truth.json
rc=$(run_case "synth --params p.json --duration 1 -o @" l.csv)
check_eval "synth: OUT.truth.json as a link is followed" '[ "$rc" = 0 ] && [ -L l.truth.json ] && grep -q format s.truth.json'
cp p.json q.truth.json
before=$(sum_of q.truth.json)
rc=$(run_case "synth --params q.truth.json --duration 1 -o @" q.csv)
check_eval "synth whose OUT.truth.json is its --params input: 73, input untouched, no OUT.csv" \
  '[ "$rc" = 73 ] && [ "$(sum_of q.truth.json)" = "$before" ] && [ ! -e q.csv ]'
check_eval "'-' as an output: 73 with the reason" \
  '[ $(code "$BIN" replay d.csv --params p.json -o -) = 73 ] && grep -q "give a file name" err.txt'
check_eval "a directory as an output: 73" '[ $(code "$BIN" replay d.csv --params p.json -o figs) = 73 ]'

# a file-size limit: the write fails (EFBIG) with the signal ignored, or the
# signal ends the run; either way no partial file and no temporary file
echo old > big.csv
rc=$( (ulimit -f 64; trap '' XFSZ; "$BIN" replay d.csv --params p.json -o big.csv --quiet > /dev/null 2> err.txt; echo $?) )
check_eval "file-size limit (SIGXFSZ ignored): 73 'File too large', the old file kept" \
  '[ "$rc" = 73 ] && grep -q "File too large" err.txt && [ "$(cat big.csv)" = old ]'
rc=$( (ulimit -f 64; "$BIN" replay d.csv --params p.json -o big.csv --quiet > /dev/null 2> /dev/null; echo $?) )
check_eval "file-size limit (SIGXFSZ): killed by the signal (exit $rc), old file kept, no temporary file" \
  '[ "$rc" = 153 ] && [ "$(cat big.csv)" = old ] && no_leftovers .'

# signals: the temporary file of an output being written is removed
# (env --default-signal: a background job of a script starts with SIGINT
# ignored, and lugrefit leaves an ignored signal ignored)
# A long write: replay -o of 2,000,000 samples, whose output file is open
# (as its temporary file) from the start and written row by row while the
# replay streams.  (A surface no longer serves: it creates its output only
# once the grid is done, and keeps its checkpoint meanwhile.)
"$BIN" synth --params p.json --duration 2000 --rate 1000 --seed 2 --truth-model zoh \
  -o long.csv --quiet 2>/dev/null
rm -f long.truth.json
# starts a long replay -o rows.csv in the background (pid) and waits until
# its temporary file exists
start_long_write() {
  env --default-signal=INT "$BIN" replay long.csv --params p.json -o rows.csv --quiet \
    > /dev/null 2>&1 &
  pid=$!
  for _ in $(seq 1 400); do
    ls rows.csv.lugrefit-*.tmp > /dev/null 2>&1 && break
    sleep 0.05
  done
}
for sig in INT TERM HUP; do
  rm -f rows.csv
  start_long_write
  seen=$(ls rows.csv.lugrefit-*.tmp 2>/dev/null | wc -l)
  kill -s "$sig" $pid
  wait $pid
  rc=$?
  check_eval "SIG$sig during replay -o: the run ends by the signal (exit $rc), its temporary file ($seen seen) is gone" \
    '[ "$seen" = 1 ] && [ "$rc" -gt 128 ] && no_leftovers . && [ ! -e rows.csv ]'
done
# a killed run (SIGKILL cannot be caught) leaves a recognisable file ...
start_long_write
kill -s KILL $pid
wait $pid 2>/dev/null
left=$(ls rows.csv.lugrefit-$pid-*.tmp 2>/dev/null | wc -l)
check_eval "SIGKILL: the leftover is named rows.csv.lugrefit-$pid-XXXXXX.tmp" '[ "$left" = 1 ]'
echo stale > other.csv.lugrefit-999999999-abcdef.tmp
# ... which the next run writing rows.csv removes (its process is gone)
"$BIN" replay d.csv --params p.json -o rows.csv --quiet > /dev/null 2>&1
check_eval "the next run writing rows.csv removes it" \
  '[ -s rows.csv ] && [ -z "$(ls rows.csv.lugrefit-*.tmp 2>/dev/null)" ]'
check_eval "... and leaves another output's files alone" '[ -e other.csv.lugrefit-999999999-abcdef.tmp ]'
rm -f other.csv.lugrefit-999999999-abcdef.tmp

finish
