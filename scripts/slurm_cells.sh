#!/bin/sh
# Slurm job array over the jobs of a unit-cell search step planned by lce-cell: line K of
# PREFIX_jobs.txt ("FEM SCENE") is array task K. A finished job (summary with its energy line) is
# skipped; an interrupted one resumes from its checkpoint. Slurm sends SIGINT 120 s before the time
# limit (--signal=B:INT@120): lce-fem writes its checkpoint and exits 130; resubmit to continue.
#
#   bin/lce-cell --plan -a A1 -b A2 --prefix out/cell BASE.scene      # writes out/cell_jobs.txt
#   n=$(wc -l < out/cell_jobs.txt)
#   jid=$(sbatch --parsable --array=1-$n scripts/slurm_cells.sh out/cell_jobs.txt)
#   # when the array is done: plan again (the next window or the optimum cells), submit, repeat;
#   # the plan says when nothing is left. As a dependency:
#   sbatch --dependency=afterany:$jid --wrap "bin/lce-cell --plan -a A1 -b A2 --prefix out/cell BASE.scene"
#   bin/lce-cell --collect -a A1 -b A2 --prefix out/cell BASE.scene   # landscape, optimum, cells row
#
# Run one task by hand: SLURM_ARRAY_TASK_ID=3 sh scripts/slurm_cells.sh out/cell_jobs.txt
#SBATCH --job-name=lce-cell
#SBATCH --cpus-per-task=4
#SBATCH --time=24:00:00
#SBATCH --signal=B:INT@120
#SBATCH --output=lce-cell_%A_%a.out
set -eu
jobs=${1:?usage: sbatch --array=1-N scripts/slurm_cells.sh PREFIX_jobs.txt}
task=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (set SLURM_ARRAY_TASK_ID=K to run line K)}
[ -r "$jobs" ] || { echo "slurm_cells.sh: cannot read $jobs" >&2; exit 1; }
line=$(sed -n "${task}p" "$jobs")
if [ -z "$line" ]; then echo "slurm_cells.sh: $jobs has no line $task: nothing to do"; exit 0; fi
fem=${line%% *}
scene=${line#* }
out=${scene%.scene}
if [ -f "${out}_summary.txt" ] && grep -q '^energy per reference volume:' "${out}_summary.txt"; then
  echo "slurm_cells.sh: $scene finished already"; exit 0
fi
threads=${SLURM_CPUS_PER_TASK:-1}  # lce-fem uses OMP_NUM_THREADS (scene threads = 0)
export OMP_NUM_THREADS="$threads"
if [ -f "$out.ckpt" ]; then exec "$fem" -r "$scene"; fi
exec "$fem" "$scene"
