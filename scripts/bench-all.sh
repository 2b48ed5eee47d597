#!/usr/bin/env bash
# Reproduces docs/benchmarks.md: every scenario of scenarios/bench/ through `space-elevator
# bench` (all six methods at rtol 1e-4, 1e-6, 1e-8), one after another on an otherwise idle
# machine, then the criterion benches. Results in bench-out/<scenario>/ and target/criterion/.
# The elastic N = 5 cases run a 3-day window of the transit (run.duration_s = 2.6e5) with one
# repeat, the others the full transit with three.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/system-deps.sh
cargo build --release --locked --quiet
bin=target/release/space-elevator
mkdir -p bench-out
for s in rigid-fig4-2 rigid-stiff-anchor elastic-n3-m3; do
  "$bin" bench "scenarios/bench/$s.toml" --repeat 3 --out "bench-out/$s" | tee "bench-out/$s.txt"
done
for s in elastic-n5-m20 elastic-n5-m50 elastic-n5-m100 elastic-n5-m50-e10 elastic-n5-m50-e100 elastic-n5-m50-e1000 elastic-n5-m50-undamped; do
  "$bin" bench "scenarios/bench/$s.toml" --repeat 1 --set run.duration_s=2.6e5 --out "bench-out/$s" | tee "bench-out/$s.txt"
done
# Finite-element ribbon, 1,000 elements, first day of the Fig. 4.2 transit (docs/benchmarks.md).
"$bin" bench scenarios/bench/fem-fig4-2-1000.toml --rtol 1e-6 --repeat 1 --reference-rtol 1e-8 \
  --methods bdf2,ARKODE_ESDIRK324L2SA_4_2_3,erk-dp --out bench-out/fem-fig4-2-1000 | tee bench-out/fem-fig4-2-1000.txt
cargo bench --locked --bench models
