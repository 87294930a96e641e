# The benchmark scripts' test (sourced, not run): a synthetic 12,000-sample
# test of the thesis's 13-kip damper made by `lugrefit synth` (59.995 s at
# 200 Hz, 266 N of force noise, seed 5), no start file needed.
# Needs BIN (the program) and W (a scratch folder); sets P (the true
# parameter set, W/p.json) and T (the test, W/t.csv).
P="$W/p.json" T="$W/t.csv"
cat > "$P" <<'J'
{"format": "lugrefit-params/1", "model": "lugre",
 "parameters": {"sigma0": {"value": 1.5762e9}, "sigma1": {"value": 2.0e5},
  "sigma2": {"value": 1.7513e5}, "Fc": {"value": 53240}, "Fs": {"value": 62275},
  "vs": {"value": 0.003048}}}
J
"$BIN" synth --params "$P" --duration 59.995 --rate 200 --noise 266N --seed 5 -o "$T" 2>/dev/null
