# SLURM cluster profile: every job (each DEM solve among them) is one sbatch job.
#   pip install snakemake-executor-plugin-slurm
#   snakemake --profile workflow/profiles/slurm                 # from the repository root
#   snakemake --profile workflow/profiles/slurm -n              # dry run (what would be submitted)
# Site-specific: put your account and partition in default-resources (or pass
# --default-resources slurm_account=... slurm_partition=... on the command line).
# Rule threads become --cpus-per-task, mem_mb --mem, runtime (minutes) --time.
# The whole tree must be on a file system shared by the login and compute nodes (the default of
# the plugin); numba's kernel cache (dem/__pycache__) is then shared too, so only the first job
# of a kind pays the compilation.
executor: slurm
jobs: 100                 # jobs in the queue at once
latency-wait: 60          # seconds to wait for outputs to appear on the shared file system
rerun-triggers: [mtime, params, input, code]
keep-incomplete: false
printshellcmds: true
default-resources:
  # slurm_account: "my_account"
  # slurm_partition: "compute"
  mem_mb: 1000
  runtime: 10             # minutes
set-threads:
  # DEM solves: the numba kernels run on this many threads (deterministic for any count)
  calibration: 2
  flexure: 2
  prediction: 2
  fitted_flexure: 2
  mix_beam: 2
  grading_calibration: 2   # graded mix model: one calibration per distinct grading
  grading_packing: 1
  packing: 1
  specimen_packing: 1
  diagnosis: 2             # with --simulator dem each candidate refit re-runs the beam
  # stages that read DEM results (their code reaches the solver's modules); light
  beam_fit: 1
  leave_one_out: 1
  mix_params: 1
  mix_sweep: 1
  mix_targets: 1
  report: 1
set-resources:
  # measured on the default config (2-core machine): a 535 mm beam (6,534 spheres) 10 s,
  # peak RSS ~200 MiB; 4x headroom for the memory, ~20x for the time (first-call compilation,
  # slower nodes); the calibration runs ~19 virtual tests (13 + 6 for the scatter)
  calibration: {mem_mb: 2000, runtime: 60}
  flexure: {mem_mb: 2000, runtime: 30}
  prediction: {mem_mb: 2000, runtime: 30}
  fitted_flexure: {mem_mb: 2000, runtime: 30}
  mix_beam: {mem_mb: 2000, runtime: 30}
  grading_calibration: {mem_mb: 2000, runtime: 60}
  grading_packing: {mem_mb: 1000, runtime: 15}
  packing: {mem_mb: 1000, runtime: 15}
  specimen_packing: {mem_mb: 1000, runtime: 15}
  diagnosis: {mem_mb: 2000, runtime: 60}
  beam_fit: {mem_mb: 1000, runtime: 15}
  leave_one_out: {mem_mb: 1000, runtime: 15}
  mix_params: {mem_mb: 1000, runtime: 15}
  mix_sweep: {mem_mb: 1000, runtime: 15}
  mix_targets: {mem_mb: 1000, runtime: 15}
  report: {mem_mb: 1000, runtime: 15}
