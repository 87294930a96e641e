#!/bin/sh
# Regenerates the synthetic data sets in datasets/ from the lugrefit program.
#
#   sh datasets/make-datasets.sh            # uses build/bin/lugrefit
#   LUGREFIT=/path/to/lugrefit sh datasets/make-datasets.sh
#
# Run from anywhere; it works from the repository root so that the command
# recorded in each file's '#' line (and in its .truth.json) uses the same
# relative paths, and the output is byte-for-byte the committed files.
set -eu
cd "$(dirname "$0")/.."
LUGREFIT=${LUGREFIT:-build/bin/lugrefit}
P=datasets/friction-13kip.params.json

# The default data set: the thesis-like non-harmonic ±0.2 in history, 50 s
# at 200 Hz, 300 N force noise, stroke recorded with a 1e-5 in LVDT step.
"$LUGREFIT" synth --params "$P" --program thesis --duration 50 --rate 200 \
    --amplitude 0.2in --noise 300N --quantize 1e-5in --seed 1 \
    -o datasets/friction-13kip.csv

# The same test (same stroke, same force-noise realisation) with a coarse
# 1e-4 in LVDT step: the differenced velocity chatters (try --smooth auto).
"$LUGREFIT" synth --params "$P" --program thesis --duration 50 --rate 200 \
    --amplitude 0.2in --noise 300N --quantize 1e-4in --seed 1 \
    -o datasets/friction-13kip-lvdt.csv

# A harmonic test for contrast: 0.5 Hz sine, ±0.2 in, 20 s.
"$LUGREFIT" synth --params "$P" --program sine --frequency 0.5 --duration 20 \
    --rate 200 --amplitude 0.2in --noise 300N --quantize 1e-5in --seed 2 \
    -o datasets/friction-13kip-sine.csv

# The same 13-kip test with a hidden effect, for `lugrefit tour` and
# `lugrefit diagnose`: the friction fades as the device heats (thermal:
# fade 3e-6 1/J, tau 60 s; see friction-13kip-hot.params.json).
"$LUGREFIT" synth --params datasets/friction-13kip-hot.params.json --program thesis \
    --duration 50 --rate 200 --amplitude 0.2in --noise 300N --quantize 1e-5in --seed 3 \
    -o datasets/friction-13kip-hot.csv
