#!/bin/bash
# A sweep as a Slurm job array: one shard per array task, then one merge.
#
#   jid=$(sbatch --parsable --array=0-7 scenarios/cluster/sweep.slurm scenarios/robustness_disturbance.toml 200 out/sweep/cluster)
#   sbatch --dependency=afterok:$jid --wrap "delta-twin sweep merge out/sweep/cluster"
#
# Each task runs `sweep --shard auto`, which reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN
# and SLURM_ARRAY_TASK_COUNT, so the array may be any range (0-7, 1-8, ...). Every task must
# get the same FILE, SAMPLES and SEED; the output folder must be on a filesystem all nodes
# share. The results are the same, byte for byte, as one `delta-twin sweep` on one machine.
#SBATCH --job-name=delta-twin-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=delta-twin-sweep_%A_%a.log
set -euo pipefail
FILE=${1:?scenario file}
SAMPLES=${2:-200}
OUT=${3:-out/sweep/cluster}
SEED=${SEED:-1}
DELTA_TWIN=${DELTA_TWIN:-delta-twin}
exec "$DELTA_TWIN" sweep "$FILE" --samples "$SAMPLES" --seed "$SEED" --jobs "${SLURM_CPUS_PER_TASK:-1}" --shard auto --out "$OUT" --json
