#!/usr/bin/env bash
# The search benchmark on the committed test suites, robot sensing: the generalist DQN against its
# blind reference, coverage, infotaxis and surge-cast on the same planned trials, one
# `quadgsl bench search` per suite (results.json/.md, trials.csv and plots into OUT/SUITE/).
#
#   bash benchmarks/bench_search_suites.sh [OUT] [SUITE ...]
#   SEEDS=0-1 bash benchmarks/bench_search_suites.sh docs/results/search wide   # fewer seeds
#
# Policies: DQN=dqn:generalist and BLIND=dqn-blind:generalist-blind by default (the shipped
# checkpoints; give DQN=dqn:RUN/policy_STEPS.pt to bench a run of your own). The suites' fields
# are built into the cache on first use (a 15 m map ~1 min, a 20-30 m `large` map up to ~26 min).
set -euo pipefail
OUT=${1:-docs/results/search}
shift || true
SUITES=("$@")
[[ ${#SUITES[@]} -gt 0 ]] || SUITES=(wide gaden-like classic paper large)
DQN=${DQN:-dqn:generalist}
BLIND=${BLIND:-dqn-blind:generalist-blind}
SEED_FLAG=()
[[ -n "${SEEDS:-}" ]] && SEED_FLAG=(--seeds "$SEEDS")
for suite in "${SUITES[@]}"; do
  python -m quadgsl bench search --suite "$suite" --sensing robot "${SEED_FLAG[@]}" \
    --policy "$DQN" "$BLIND" coverage infotaxis surge-cast \
    --out "$OUT/$suite" --json | tail -1 > "$OUT/$suite.json"
  echo "$suite: $OUT/$suite/results.md"
done
