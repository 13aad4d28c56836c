#!/usr/bin/env bash
# One shard of a formation_sweep as a task of a Slurm job array; the array
# is the sweep, task K of N runs shard K/N into OUT.shardK. Then merge:
#
#   job=$(sbatch --parsable --array=1-16 launch_scripts/slurm_sweep.sh runs/sweep \
#           scenarios/fig2_n4_alpha1.yaml --grid formation.k_sk=0.1:50:0.5 \
#           --grid formation.k_r=1:500:5 --set duration_s=5)
#   sbatch --dependency=afterok:$job --wrap \
#     "build/sweep/formation_sweep merge runs/sweep runs/sweep.shard*"
#
# Usage: slurm_sweep.sh OUT SCENARIO SWEEP_OPTIONS...   (under sbatch --array=A-B)
# The array may start anywhere (K = task id - first id + 1, N = task count);
# threads per task: --cpus-per-task (default all the node's cores). Every
# task must see the same scenario file and options (merge checks it).
# Environment: BUILD_DIR (default build/).
#SBATCH --job-name=formation_sweep
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
root=${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}
build=${BUILD_DIR:-$root/build}
out=${1:?usage: slurm_sweep.sh OUT SCENARIO SWEEP_OPTIONS... (under sbatch --array)}
shift
: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task: submit with sbatch --array=1-N}"
n=${SLURM_ARRAY_TASK_COUNT:?not a Slurm array task: submit with sbatch --array=1-N}
k=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-1} + 1))
jobs=()
[ -n "${SLURM_CPUS_PER_TASK:-}" ] && jobs=(--jobs "$SLURM_CPUS_PER_TASK")
exec "$build/sweep/formation_sweep" "$@" --shard "$k/$n" --out "$out.shard$k" --no-plot "${jobs[@]}"
