#!/usr/bin/env bash
# Makes the seed corpora of the fuzz harnesses from the shipped data and the
# tests: seed.sh SRC_DIR OUT_DIR  ->  OUT_DIR/{csv,params,model,replay,ground}/
set -eu
SRC=$1 OUT=$2
mkdir -p "$OUT"/{csv,params,model,replay,ground}
# CSV: the head of every shipped test (the fuzzer's inputs stay small), the
# malformed-input corpus and the issue's reproducers
for f in "$SRC"/datasets/*.csv; do
  head -n 60 "$f" > "$OUT/csv/head-$(basename "$f")"
done
cp "$SRC"/tests/corpus/csv/* "$SRC"/tests/corpus/findings/*.csv "$SRC"/tests/corpus/good/data.csv "$OUT/csv/"
# parameter files: the shipped ones, the fits, the corpus
for f in "$SRC"/datasets/*.json "$SRC"/fits/*.json; do cp "$f" "$OUT/params/$(basename "$(dirname "$f")")-$(basename "$f")"; done
cp "$SRC"/tests/corpus/params/* "$SRC"/tests/corpus/findings/*.json "$SRC"/tests/corpus/good/params.json "$OUT/params/"
# model strings, --units values, quantities
cp "$SRC"/tests/corpus/model/* "$OUT/model/"
for f in "$SRC"/tests/corpus/units/*; do cp "$f" "$OUT/model/units-$(basename "$f")"; done
k=0
for s in lugre lugre+thermal lugre+backlash+asymmetry lugre+sensor-delay+offset+spring \
         lugre+stribeck-shape+position+nonlinear-viscous+frictional-lag+inertia+sigma1-velocity \
         time=s,stroke=in,force=kip "voltage=V, velocity = in/s" 0.2in 5mm 12kip 300N 1e-4in; do
  printf '%s' "$s" > "$OUT/model/seed-$k"; k=$((k + 1))
done
# replay: bytes choosing effects, parameters and a history (fixed seeds)
python3 - "$OUT/replay" <<'PY'
import random, sys
r = random.Random(13)
for k in range(64):
    n = r.choice([16, 64, 200, 400])
    b = bytes(r.getrandbits(8) for _ in range(n))
    if k < 16:                                  # one effect each, then none
        b = bytes([(1 << k) >> 8 & 0xff, (1 << k) & 0xff]) + b[2:]
    open(f"{sys.argv[1]}/seed-{k:02d}", "wb").write(b)
PY
# ground motions: the corpus (AT2 and CSV, good and bad), and the head of
# the El Centro record when ../shared is there (not part of the project)
cp "$SRC"/tests/corpus/ground/* "$OUT/ground/"
for f in "$SRC"/../shared/datasets/ground-motions/*.AT2; do
  if [ -f "$f" ]; then head -n 40 "$f" > "$OUT/ground/head-$(basename "$f")"; fi
done
echo "seeds in $OUT: $(ls "$OUT/csv" | wc -l) csv, $(ls "$OUT/params" | wc -l) params, $(ls "$OUT/model" | wc -l) model, $(ls "$OUT/replay" | wc -l) replay, $(ls "$OUT/ground" | wc -l) ground"
