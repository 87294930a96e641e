#!/usr/bin/env bash
# Whole-process timing of `lugrefit fit` on a synthetic 12,000-sample test
# with no start file: process start, CSV read, fit, output.  Prints the
# median and quartiles of N runs (default 21), and, for a baseline measured
# in the same run, the median of `lugrefit replay` on the same file.
# usage: tools/bench-fit-process.sh [LUGREFIT_BIN] [N]
set -eu
BIN=${1:-build/bin/lugrefit}
N=${2:-21}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
. "$(dirname "$0")/bench-test-data.sh"
median() { sort -g | awk '{a[NR]=$1} END {printf "median %.4f s (quartiles %.4f .. %.4f), %d runs\n", a[int((NR+1)/2)], a[int((NR+3)/4)], a[int((3*NR+1)/4)], NR}'; }
run() { for _ in $(seq "$N"); do
          s=$(date +%s.%N); "$@" >/dev/null 2>&1; e=$(date +%s.%N)
          awk -v s="$s" -v e="$e" 'BEGIN {print e - s}'; done | median; }
printf 'fit    (whole process): '; run "$BIN" fit "$T" --quiet
printf 'replay (whole process): '; run "$BIN" replay "$T" --params "$P" --quiet
