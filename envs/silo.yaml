# Python side of the workflow for `snakemake --use-conda`; the default set-up
# (./run) uses the pinned requirements.txt in .venv instead. LIGGGHTS itself comes
# from Debian (`apt-get install liggghts`), it is not on conda channels.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../requirements.txt
