#!/usr/bin/env bash
# The flake check of docs/robustness.md: the full test suite N times in a row (default 20) on a
# fresh clone of HEAD, one summary line per run (exit code, seconds, pytest's last line, load).
#   bash benchmarks/repeat_suite.sh [N] [--load]
# --load also runs two CPU-bound processes for the whole check (the "under load" condition).
set -uo pipefail
n=${1:-20}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
git clone -q "$root" "$work/quadgsl"
[ -e "$root/../shared" ] && ln -s "$root/../shared" "$work/shared"
hogs=()
if [ "${2:-}" = "--load" ]; then
  for _ in 1 2; do (while :; do :; done) & hogs+=($!); done
fi
cd "$work/quadgsl"
export MUJOCO_GL=egl PYTHONPATH="$work/quadgsl" QUADGSL_CACHE="$work/cache"
failed=0
for i in $(seq 1 "$n"); do
  s=$(date +%s)
  python -m pytest -q -x -p no:cacheprovider > "$work/run_$i.log" 2>&1
  rc=$?
  [ $rc -ne 0 ] && failed=$((failed + 1))
  echo "run $i rc=$rc $(( $(date +%s) - s ))s $(tail -1 "$work/run_$i.log") load=$(cut -d' ' -f1 /proc/loadavg)"
done
for p in "${hogs[@]}"; do kill "$p"; done
echo "$n runs, $failed failed (logs in $work)"
[ $failed -eq 0 ]
