# SLURM cluster profile: every job (each DEM solve among them) is one sbatch job.
#   pip install snakemake-executor-plugin-slurm
#   snakemake --profile workflow/profiles/slurm                 # from the repository root
#   snakemake --profile workflow/profiles/slurm -n              # dry run (what would be submitted)
# Site-specific: put your account and partition in default-resources (or pass
# --default-resources slurm_account=... slurm_partition=... on the command line).
# Rule threads become --cpus-per-task, mem_mb --mem, runtime (minutes) --time (workflow/resources.yaml).
# The whole tree must be on a file system shared by the login and compute nodes (the default of
# the plugin); numba's kernel cache (dem/__pycache__) is then shared too, so only the first job
# of a kind pays the compilation.
executor: slurm
jobs: 100                 # jobs in the queue at once
latency-wait: 60          # seconds to wait for outputs to appear on the shared file system
rerun-triggers: [mtime, params, input, code]
keep-incomplete: false
printshellcmds: true
# Threads, mem_mb and runtime of every rule come from workflow/resources.yaml (the rules read it);
# only the site's account and partition go here:
# default-resources:
#   slurm_account: "my_account"
#   slurm_partition: "compute"
