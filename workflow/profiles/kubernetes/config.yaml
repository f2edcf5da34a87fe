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
# Threads, mem_mb and runtime of every rule come from workflow/resources.yaml (the rules read it).
