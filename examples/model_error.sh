#!/usr/bin/env bash
# The first-order model's error on W, W* and β against the higher-order (Galerkin) model,
# on random populations of the repository's generator: N = 10 cracks, I = 0.2, 0.4, 0.6,
# SEEDS seeds each, the README's load (f = 0.6, S0 = −(1, 0, 1), S1 = (0, 1, 0)) at λ = 1.5
# and λ = 5, `--modes auto` (mode tolerance 1e-6).
#
# Prints a Markdown table: per I and λ, the mean and max over seeds of
# |first-order / galerkin − 1| for W (and the signed mean) (= W*, the same normalisation in both models) and β,
# the range of the modes per crack used and the share of cracks with partial slip (some
# nodes slipping while others stick during part of the steady cycle). Runs that exit 3 (the
# answer is not guaranteed) are counted and left out. Every run's JSON is kept under $OUT.
#
# Usage: examples/model_error.sh [SEEDS]     (default 20; binary: $CRACKDAMP, else cargo run)
# Needs python3 (standard library only) to aggregate the JSON.
set -euo pipefail

SEEDS=${1:-20}
OUT=${OUT:-model-error}
if [[ -n "${CRACKDAMP:-}" ]]; then
  CD=("$CRACKDAMP")
else
  CD=(cargo run --release --quiet --)
fi
mkdir -p "$OUT"

for I in 0.2 0.4 0.6; do
  for S in $(seq 1 "$SEEDS"); do
    set_file="$OUT/set-I$I-s$S.txt"
    # A seed whose cracks would intersect before reaching I is skipped (generate says why).
    if ! "${CD[@]}" generate --n 10 --mean-a 0.1 --seed "$S" --target-i "$I" -o "$set_file" 2>"$OUT/generate.err"; then
      echo "note: I = $I, seed $S skipped: $(cat "$OUT/generate.err")" >&2
      continue
    fi
    for L in 1.5 5; do
      # Exit 3 (no guaranteed steady state in either model) is kept and reported, not fatal.
      "${CD[@]}" cycle "$set_file" --friction 0.6 --s0=-1,0,-1 --s1 0,1,0 --lambda "$L" \
        --model galerkin --compare-models --json >"$OUT/cycle-I$I-s$S-l$L.json" || [[ $? == 3 ]]
    done
  done
done

python3 - "$OUT" <<'EOF'
import glob, json, os, re, sys

out = sys.argv[1]
rows = {}
for path in sorted(glob.glob(os.path.join(out, "cycle-*.json"))):
    i, s, lam = re.match(r"cycle-I([\d.]+)-s(\d+)-l([\d.]+)\.json", os.path.basename(path)).groups()
    with open(path) as fh:
        v = json.load(fh)
    c = v["compare_models"]
    r = rows.setdefault((float(i), float(lam)), {"W": [], "dW": [], "beta": [], "modes": [], "partial": [], "exit3": 0})
    if v["status"] != "converged" or c["first_order"]["status"] != "converged" or v.get("unverified_events"):
        # Exit 3: the answer is not guaranteed, so it is counted but left out of the statistics.
        r["exit3"] += 1
        print(f"note: {path}: status {v['status']} (unverified events {v.get('unverified_events')}) / "
              f"first order {c['first_order']['status']}: left out", file=sys.stderr)
        continue
    for key in ("W", "beta"):
        fo, conv = c["first_order"][key], c["galerkin"][key]
        r[key].append(abs(fo / conv - 1.0) if conv != 0 else abs(fo - conv))
    r["dW"].append(c["first_order"]["W"] / c["galerkin"]["W"] - 1.0)
    r["modes"] += v["modes"]
    r["capped"] = r.get("capped", 0) + sum(m >= 256 for m in v["modes"])
    r["partial"].append(len(v["partial_slip_cracks"]) / len(v["modes"]))

print("| I | λ | runs (+ exit 3, left out) | mean ΔW/W | mean \\|ΔW/W\\| (= ΔW*/W*) | max \\|ΔW/W\\| | mean \\|Δβ/β\\| | max \\|Δβ/β\\| | modes per crack | cracks with partial slip |")
print("|---|---|---|---|---|---|---|---|---|---|")
for (i, lam), r in sorted(rows.items()):
    n = len(r["W"])
    mw, xw = sum(r["W"]) / n, max(r["W"])
    mb, xb = sum(r["beta"]) / n, max(r["beta"])
    sw = sum(r["dW"]) / n
    print(f"| {i} | {lam:g} | {n} (+{r['exit3']}) | {100*sw:+.2f} % | {100*mw:.2f} % | {100*xw:.2f} % | {100*mb:.1f} % | {100*xb:.1f} % "
          f"| {min(r['modes'])}–{max(r['modes'])} (mean {sum(r['modes'])/len(r['modes']):.1f}"
          f"{'; %d at the cap 256' % r['capped'] if r.get('capped') else ''}) "
          f"| {100*sum(r['partial'])/n:.0f} % |")
EOF
