# Kubernetes profile: every job (each DEM solve among them) is one pod.
#   pip install snakemake-executor-plugin-kubernetes snakemake-storage-plugin-s3
#   snakemake --profile workflow/profiles/kubernetes --default-storage-prefix s3://BUCKET/concrete-dem
# Kubernetes pods share no file system: inputs and outputs go through the default storage
# provider (S3 here), the sources are deployed to each pod by Snakemake, and the container image
# must have this package installed (`pip install .` of this repository, which brings numpy, scipy,
# pandas, h5py, matplotlib, numba, snakemake): the workflow scripts import stageio, gradation and dem.
# Site-specific: the image, the namespace, the bucket.
executor: kubernetes
jobs: 50
container-image: "concrete-dem:latest"   # site-specific: an image with this package installed
kubernetes-namespace: default
kubernetes-cpu-scalar: 0.95           # k8s keeps a share of each node's CPUs for itself
default-storage-provider: s3
# default-storage-prefix: s3://BUCKET/concrete-dem
rerun-triggers: [mtime, params, input, code]
keep-incomplete: false
printshellcmds: true
default-resources:
  mem_mb: 1000
  runtime: 10
set-threads:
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
