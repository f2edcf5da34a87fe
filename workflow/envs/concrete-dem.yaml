# The environment of every rule under `snakemake --use-conda` (conda/mamba): the run-time
# dependencies of pyproject.toml's [project] dependencies, from conda-forge, with the same lower
# bounds (tests/test_environment.py fails when the two lists differ).  The package's own code is
# not installed here: each rule's script imports this repository's stageio, gradation and dem
# (the files the rule declares as code inputs).
name: concrete-dem
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python>=3.11
  - numpy>=1.26
  - scipy>=1.11
  - pandas>=2.0
  - h5py>=3.9
  - matplotlib>=3.7
  - numba>=0.59
  - snakemake>=9,<10
  - pyyaml>=6
  - jsonschema>=4
