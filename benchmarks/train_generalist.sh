#!/usr/bin/env bash
# Retrain the search DQN for generalization: validation maps → training pool → train → select →
# benchmark on the validation and test suites. Every step is a plain quadgsl command; the fields
# are content-keyed in the cache ($QUADGSL_CACHE or ~/.cache/quadgsl), so a rerun builds nothing.
#
#   benchmarks/train_generalist.sh [OUT]             the full recipe (default OUT=runs/generalist)
#   PILOT=1 benchmarks/train_generalist.sh runs/pilot   the small pilot (6.9 min after its field
#                                                       builds on 2 cores at load 1-2)
# Knobs (environment): FAMILIES, POOL, STEPS, COARSE, SHAPING, TRIALS, POOL_DURATION, BLIND=0
# (no blind run), TRAIN_FLAGS="--noise-gain 0.5 2" (extra train flags, both runs), SELECT_BUDGET=150
# (select on success within 150 decisions), SUITES="wide large" (the test suites benched).
#
# Expected costs on 2 cores (measured pieces in docs/search.md, "Training a generalist"):
#   fields: a 15 m map (classic, wide, gaden-like) 15-80 s per build under load 5-6, two at a
#   time (--workers 2); 48 maps ≈ 15-30 min once. A large (20-30 m) map costs up to ~26 min at its
#   300 s duration; the pool shortens its pool maps with --pool-duration (the test maps keep theirs).
#   training: ~2200 steps/s between evaluations at 32 environments (pilot, load 1-2): 1e6 steps
#   ≈ 8-12 min per network with its evaluations; the sighted and blind runs fit 60 min.
#   selection: snapshots × validation maps × TRIALS episodes, batched (minutes).
# Seeds: the pool draws --pool-seed 2000 (+1 per family); test seeds (2, 1301-1303) and validation
# seeds (4, 1311-1313, 1321-1323, 1331-1333) are refused by the pool and never trained on.
set -euo pipefail

OUT=${1:-runs/generalist}
PILOT=${PILOT:-0}
Q="nice -n 19 python -m quadgsl"

if [[ "$PILOT" == 1 ]]; then
  FAMILIES=classic,wide,gaden-like; POOL=9; NVAL=2; STEPS=${STEPS:-300000}
  EVAL_EVERY=${EVAL_EVERY:-50000}; TRIALS=${TRIALS:-20}
  COARSE=2; DURATION_FLAG=()
else
  FAMILIES=${FAMILIES:-classic,wide,gaden-like,large}; POOL=${POOL:-48}; NVAL=${NVAL:-4}
  STEPS=${STEPS:-1000000}; EVAL_EVERY=${EVAL_EVERY:-100000}; TRIALS=${TRIALS:-50}
  COARSE=${COARSE:-4}; DURATION_FLAG=(--pool-duration "${POOL_DURATION:-150}")
fi
# potential-based reward shaping (training only, quadgsl.search.shaping), the same for both runs
SHAPING=${SHAPING:-0.02}
# extra train flags for both runs, e.g. TRAIN_FLAGS="--noise-gain 0.5 2"
read -ra EXTRA <<< "${TRAIN_FLAGS:-}"
VAL="$OUT/val"
mkdir -p "$VAL"

# 1. validation maps of the same families (validation seeds: never test, never pool)
declare -A VSEED=([classic]=4 [wide]=1311 [large]=1321 [gaden-like]=1331)
declare -A VPREFIX=([classic]=val [wide]=wide_val [large]=large_val [gaden-like]=gaden_val)
IFS=, read -ra FAMS <<< "$FAMILIES"
for f in "${FAMS[@]}"; do
  $Q fields generate --family "$f" --seed "${VSEED[$f]}" --n "$NVAL" --prefix "${VPREFIX[$f]}" \
    --out "$VAL" > /dev/null
done

# 2. pool + training (robot sensing, coarse second window, release-rate gain per episode);
#    the pool's fields are built first, two processes, with a progress bar
$Q train --families "$FAMILIES" --pool "$POOL" --pool-seed 2000 "${DURATION_FLAG[@]}" \
  --coarse "$COARSE" --conc-gain 0.3 3 --shaping "$SHAPING" --sensing robot --steps "$STEPS" \
  --eval-every "$EVAL_EVERY" --checkpoint-every "$EVAL_EVERY" --eval-trials "$TRIALS" \
  --eval-scenarios "$VAL"/*.toml --out "$OUT/sighted" "${EXTRA[@]}" --json | tail -1 \
  > "$OUT/sighted.json"

# 3. the dqn-blind reference: the same recipe without the concentration and wind channels
if [[ "${BLIND:-1}" == 1 ]]; then
  $Q train --families "$FAMILIES" --pool "$POOL" --pool-seed 2000 "${DURATION_FLAG[@]}" \
    --coarse "$COARSE" --blind --shaping "$SHAPING" --sensing robot --steps "$STEPS" \
    --eval-every "$EVAL_EVERY" --checkpoint-every "$EVAL_EVERY" --eval-trials "$TRIALS" \
    --eval-scenarios "$VAL"/*.toml --out "$OUT/blind" "${EXTRA[@]}" --json | tail -1 \
    > "$OUT/blind.json"
fi

# 4. model selection on the validation maps, per family (test maps never used); SELECT_BUDGET=N
#    scores success within N decisions (select_checkpoint.py --budget)
BUDGET_FLAG=()
[[ -n "${SELECT_BUDGET:-}" ]] && BUDGET_FLAG=(--budget "$SELECT_BUDGET")
for run in sighted blind; do
  [[ -d "$OUT/$run" ]] || continue
  nice -n 19 python benchmarks/select_checkpoint.py --run "$OUT/$run" --scenarios "$VAL"/*.toml \
    --trials "$TRIALS" "${BUDGET_FLAG[@]}" --json | tail -1 > "$OUT/select_$run.json"
done
BEST=$(python -c "import json,sys;print(json.load(open(sys.argv[1]))['best']['checkpoint'])" \
  "$OUT/select_sighted.json")
BLIND_SPEC=dqn-blind
if [[ -f "$OUT/select_blind.json" ]]; then
  BLIND_SPEC="dqn-blind:$(python -c "import json,sys;print(json.load(open(sys.argv[1]))['best']['checkpoint'])" \
    "$OUT/select_blind.json")"
fi

# 5. benchmark: the selected checkpoint against the references and baselines, on the validation
#    maps (the pilot) and, for the full recipe, on the test suites (SUITES="wide large gaden-like")
POLICIES=("dqn:$BEST" "$BLIND_SPEC" coverage infotaxis surge-cast)
$Q bench search --scenarios "$VAL"/*.toml --trials "${BENCH_TRIALS:-10}" --policy "${POLICIES[@]}" \
  --sensing robot --out "$OUT/bench_val" --json | tail -1 > "$OUT/bench_val.json"
if [[ "$PILOT" != 1 ]]; then
  for suite in ${SUITES:-wide large gaden-like classic paper}; do
    $Q bench search --suite "$suite" --policy "${POLICIES[@]}" --sensing robot \
      --out "$OUT/bench_$suite" --json | tail -1 > "$OUT/bench_$suite.json"
  done
fi
echo "selected: $BEST"
