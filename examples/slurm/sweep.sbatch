#!/bin/bash
# A sweep on a SLURM cluster: one MPI rank per node, its threads on the node's cores.
#   sbatch examples/slurm/sweep.sbatch examples/sweeps/monte_carlo.yaml results/mc
# The rows go to OUT.partial/results.csv as they finish; if the job hits its wall time,
# submit it again with RESUME=1 and it continues where it stopped:
#   RESUME=1 sbatch examples/slurm/sweep.sbatch examples/sweeps/monte_carlo.yaml results/mc
# OUT must be on a file system that the first node can write (rank 0 writes every file).
#SBATCH --job-name=ampc-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --time=02:00:00
#SBATCH --output=ampc-sweep-%j.log
set -euo pipefail
config=${1:?usage: sbatch sweep.sbatch SWEEP.yaml OUT}
out=${2:?usage: sbatch sweep.sbatch SWEEP.yaml OUT}
resume=()
if [[ "${RESUME:-0}" == 1 ]]; then resume=(--resume); fi
# srun starts one ampc per task; --mpi makes them share the runs (rank 0 writes).
srun --mpi=pmix ampc sweep --mpi --config "$config" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --no-figures "${resume[@]}" --out "$out"
