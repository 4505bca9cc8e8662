#!/usr/bin/env bash
# Every speed figure of the README's Targets table in one sitting, one benchmark at a time (they
# would otherwise share the two cores), each output in OUT/<name>.txt with its exit code and wall
# time. The training run (benchmarks/bench_train.py, ~20 min) is left out.
#
#   bash benchmarks/run_sitting.sh [OUT]      # default results/sitting/<UTC date-time>
set -u
cd "$(dirname "$0")/.."
out=${1:-results/sitting/$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$out"
{ date -u +%FT%TZ; git rev-parse --short HEAD; uptime; } > "$out/start"
run() {
  local name=$1; shift
  echo "== $name: $*"
  local s; s=$(date +%s.%N)
  "$@" > "$out/$name.txt" 2>&1
  echo "rc=$? wall_s=$(python -c "import sys; print(round($(date +%s.%N) - $s, 1))")" | tee -a "$out/$name.txt"
}
run physics python benchmarks/bench_physics.py
run render python benchmarks/bench_render.py
run mission python benchmarks/bench_mission.py --json
run gridenv python benchmarks/bench_gridenv.py --scenario empty15 --envs 1024 --steps 200
run sampling env OMP_NUM_THREADS=1 python benchmarks/bench_sampling.py
run plume_build env OMP_NUM_THREADS=1 python benchmarks/bench_plume_build.py
run sweep python benchmarks/bench_sweep.py
run walk python benchmarks/bench_walk.py --seconds 60 --seeds 5 --workers 2 --json
run posture python benchmarks/bench_posture.py --seeds 5 --seconds 20 --workers 2 --json
run lab python benchmarks/bench_lab.py --json
run demo quadgsl demo --out "$out/demo"
run jit python benchmarks/bench_jit.py --json
for i in 1 2 3; do run "fullstack_$i" python benchmarks/bench_fullstack.py --seconds 20 --json; done
date -u +%FT%TZ > "$out/end"
echo "outputs in $out/"
