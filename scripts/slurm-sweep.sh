#!/usr/bin/env bash
# A sweep as a Slurm job array: task k of N computes the cases i ≡ k (mod N) into its own part
# file (written atomically); the merge job checks that every case is present exactly once and
# writes the CSV an unsharded run would, byte for byte. See docs/sweeps.md.
#
#   sbatch --array=0-15 scripts/slurm-sweep.sh               # 16 shards
#   sbatch --dependency=afterok:JOBID --wrap \
#     'space-elevator sweep merge sweep-parts/part-*.csv --out sweep.csv'
#
# Edit STUDY below: every task must be given the same study (scenario, --param, --set,
# --sample/--seed, --column), or the merge refuses the parts (they carry its fingerprint).
#SBATCH --job-name=space-elevator-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=sweep-parts/slurm-%A_%a.out
set -euo pipefail

STUDY=(
  scenarios/thesis-fig4-2.toml
  --sample 1000 --seed 1
  --param 'climbers[0].speed_km_h=100..400'
  --param 'climbers[0].time_ratio=0.001..1.5'
  --column max_abs_base_displacement_m
)
BIN=${SPACE_ELEVATOR:-space-elevator}
k=${SLURM_ARRAY_TASK_ID:?run this script with sbatch --array=0-(N-1)}
n=${SLURM_ARRAY_TASK_COUNT:?run this script with sbatch --array=0-(N-1)}
mkdir -p sweep-parts
"$BIN" sweep "${STUDY[@]}" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "sweep-parts/part-$k.csv"
