#!/usr/bin/env bash
# The malformed-input corpus (tests/corpus, issue 13): every case of
# tests/corpus/MANIFEST gives its exit code and its one-line message, with
# no control character on stderr; every corpus file is in the manifest.
# usage: corpus.sh LUGREFIT_BIN SRC_DIR WORK_DIR
set -u
BIN=$1 SRC=$2 W=$3
case $BIN in /*) ;; *) BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN") ;; esac
rm -rf "$W" && mkdir -p "$W" || exit 1
WORK=$W
C=$SRC/tests/corpus
cd "$C" || exit 1
. "$SRC/tests/support/clitest.sh"

trim() { local s=$1; s=${s#"${s%%[![:space:]]*}"}; s=${s%"${s##*[![:space:]]}"}; printf '%s' "$s"; }

ncase=0
declare -A listed
while IFS= read -r line; do
  case $line in '#'* | '') continue ;; esac
  IFS='|' read -r file cmd want err out <<< "$line"
  file=$(trim "$file") cmd=$(trim "$cmd") want=$(trim "$want") err=$(trim "$err")
  out=$(trim "${out:-}")
  listed[$file]=1
  ncase=$((ncase + 1))
  args=()
  read -r -a words <<< "$cmd"
  for wd in "${words[@]}"; do
    case $wd in
      '{c}') args+=("$(cat "$file")") ;;
      *) wd=${wd//\{f\}/$file}; wd=${wd//\{d\}/good/data.csv}; wd=${wd//\{p\}/good/params.json}
         args+=("$wd") ;;
    esac
  done
  timeout 600 "$BIN" "${args[@]}" > "$W/out.txt" 2> "$W/err.txt"
  got=$?
  what="$file: ${cmd//\{f\}/$file}"
  problems=""
  [ "$got" = "$want" ] || problems+=" exit $got, expected $want;"
  if [ "$err" = - ]; then
    [ -s "$W/err.txt" ] && problems+=" stderr not empty;"
  else
    grep -Eq -- "$err" "$W/err.txt" || problems+=" stderr does not match /$err/;"
    [ "$(wc -l < "$W/err.txt")" -le 1 ] || problems+=" stderr has more than one line;"
  fi
  if LC_ALL=C tr -d '\n' < "$W/err.txt" | LC_ALL=C grep -q '[[:cntrl:]]'; then
    problems+=" a control character on stderr;"
  fi
  if [ -n "$out" ] && ! grep -Eq -- "$out" "$W/out.txt"; then
    problems+=" stdout does not match /$out/;"
  fi
  if [ -z "$problems" ]; then
    ok "$what (exit $got)"
  else
    bad "$what:$problems"
    sed 's/^/    stderr: /' "$W/err.txt" | head -3 | cat -v
  fi
done < MANIFEST

# every file of the corpus is a case; and there are enough of them
orphans=""
nfiles=0
for f in csv/* params/* model/* units/* findings/* device/* structure/* ground/*; do
  nfiles=$((nfiles + 1))
  [ -n "${listed[$f]:-}" ] || orphans+=" $f"
done
check_eval "every corpus file is in the MANIFEST (missing:${orphans:- none})" '[ -z "$orphans" ]'
check_eval "the corpus has at least 60 files ($nfiles) and $ncase cases" '[ "$nfiles" -ge 60 ]'
finish
