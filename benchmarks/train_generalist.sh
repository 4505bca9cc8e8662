#!/usr/bin/env bash
# Retrain the search DQN for generalization: validation maps → training pool → train → select →
# benchmark on the validation and test suites. Every step is a plain quadgsl command; the fields
# are content-keyed in the cache ($QUADGSL_CACHE or ~/.cache/quadgsl), so a rerun builds nothing.
#
#   benchmarks/train_generalist.sh [OUT]             the full recipe (default OUT=runs/generalist)
#   PILOT=1 benchmarks/train_generalist.sh runs/pilot   the small pilot (6.9 min after its field
#                                                       builds on 2 cores at load 1-2)
# Knobs (environment): FAMILIES, POOL, STEPS, CKPT_EVERY (snapshot spacing), EVAL_EVERY (held-out
# evaluations during training; 0 = none), COARSE, SHAPING, TRIALS (selection trials per map),
# POOL_DURATION, BLIND=0 (no blind run), TRAIN_FLAGS="--noise-gain 0.5 2" (extra train flags, both
# runs), SELECT_BUDGET (score success within N decisions; 150 for the full recipe), MIN_STEP
# (snapshots scored from this step on; half the run), NVAL (validation maps per family; 8: four
# gave choices the test suites contradicted), CONFIRM_TRIALS (re-score the two best snapshots
# with seed 1; 0 = none, the default), SUITES="wide large" (the test suites benched).
#
# Expected costs on 2 cores (measured pieces in docs/search.md, "Training a generalist"):
#   fields: a 15 m map (classic, wide, gaden-like) 15-80 s per build under load 5-6, two at a
#   time (--workers 2); 48 maps ≈ 15-30 min once. A large (20-30 m) map costs up to ~26 min at its
#   300 s duration; the pool shortens its pool maps with --pool-duration (the test maps keep theirs).
#   training: the sighted and blind runs side by side, one core each: 2e6 steps took 30 min
#   (sighted, ~1100 steps/s) and 20 min (blind) on the 25 Dec half-speed host.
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
  FAMILIES=${FAMILIES:-classic,wide,gaden-like,large}; POOL=${POOL:-48}; NVAL=${NVAL:-8}
  STEPS=${STEPS:-2000000}; EVAL_EVERY=${EVAL_EVERY:-0}; TRIALS=${TRIALS:-20}
  COARSE=${COARSE:-4}; DURATION_FLAG=(--pool-duration "${POOL_DURATION:-150}")
  SELECT_BUDGET=${SELECT_BUDGET-150}; CONFIRM_TRIALS=${CONFIRM_TRIALS:-0}
fi
CKPT_EVERY=${CKPT_EVERY:-$(( EVAL_EVERY > 0 ? EVAL_EVERY : STEPS / 8 ))}
MIN_STEP=${MIN_STEP:-$(( STEPS / 2 ))}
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
#    the pool's fields are built first (two processes, with a progress bar), then
# 3. the dqn-blind reference (the same recipe without the concentration and wind channels) trains
#    beside the sighted run, one process each, once the pool is in the cache
EVAL_FLAGS=(--eval-every "$EVAL_EVERY" --checkpoint-every "$CKPT_EVERY")
(( EVAL_EVERY > 0 )) && EVAL_FLAGS+=(--eval-trials "$TRIALS" --eval-scenarios "$VAL"/*.toml)
COMMON=(--families "$FAMILIES" --pool "$POOL" --pool-seed 2000 "${DURATION_FLAG[@]}"
  --coarse "$COARSE" --shaping "$SHAPING" --sensing robot --steps "$STEPS" "${EVAL_FLAGS[@]}"
  "${EXTRA[@]}")
$Q train "${COMMON[@]}" --conc-gain 0.3 3 --out "$OUT/sighted" --json | tail -1 \
  > "$OUT/sighted.json" &
SIGHTED=$!
if [[ "${BLIND:-1}" == 1 ]]; then
  # train.csv appears when the sighted run starts training, its pool's fields built
  while [[ ! -f "$OUT/sighted/train.csv" ]] && kill -0 "$SIGHTED" 2> /dev/null; do sleep 10; done
  $Q train "${COMMON[@]}" --blind --workers 1 --out "$OUT/blind" --json | tail -1 \
    > "$OUT/blind.json" &
  wait $!
fi
wait "$SIGHTED"

# 4. model selection on the validation maps, per family (test maps never used): every snapshot
#    from MIN_STEP on, TRIALS per map (seed 0); then the two best again with CONFIRM_TRIALS per map
#    and seed 1 (other starts), which names the chosen one. SELECT_BUDGET=N scores success within
#    N decisions (select_checkpoint.py --budget)
BUDGET_FLAG=()
[[ -n "${SELECT_BUDGET:-}" ]] && BUDGET_FLAG=(--budget "$SELECT_BUDGET")
SEL=(nice -n 19 python benchmarks/select_checkpoint.py --scenarios "$VAL"/*.toml "${BUDGET_FLAG[@]}")
for run in sighted blind; do
  [[ -d "$OUT/$run" ]] || continue
  "${SEL[@]}" --run "$OUT/$run" --trials "$TRIALS" --min-step "$MIN_STEP" --json | tail -1 \
    > "$OUT/select_$run.json"
  CHOSEN="$OUT/select_$run.json"
  if (( ${CONFIRM_TRIALS:-0} > 0 )); then
    read -ra TOP2 <<< "$(python -c "import json,sys
rows = json.load(open(sys.argv[1]))['snapshots']
key = 'success_within_budget' if 'success_within_budget' in rows[0] else 'success_rate'
rows.sort(key=lambda r: (-r[key], r['mean_steps']))
print(' '.join(r['checkpoint'] for r in rows[:2]))" "$OUT/select_$run.json")"
    "${SEL[@]}" --checkpoints "${TOP2[@]}" --trials "$CONFIRM_TRIALS" --seed 1 --json | tail -1 \
      > "$OUT/confirm_$run.json"
    CHOSEN="$OUT/confirm_$run.json"
  fi
  cp "$CHOSEN" "$OUT/chosen_$run.json"
done
BEST=$(python -c "import json,sys;print(json.load(open(sys.argv[1]))['best']['checkpoint'])" \
  "$OUT/chosen_sighted.json")
BLIND_SPEC=dqn-blind
if [[ -f "$OUT/chosen_blind.json" ]]; then
  BLIND_SPEC="dqn-blind:$(python -c "import json,sys;print(json.load(open(sys.argv[1]))['best']['checkpoint'])" \
    "$OUT/chosen_blind.json")"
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
