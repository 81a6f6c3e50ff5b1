# SLURM cluster profile: `snakemake --profile workflow/profiles/slurm`
# Needs snakemake-executor-plugin-slurm (pip install "sphstudy[workflow]"). Each run is one
# job; runtime, mem_mb and cpus_per_task come from config.yaml (resources, threads).
executor: slurm
jobs: 50
latency-wait: 60
retries: 1
default-resources:
  runtime: 60
  mem_mb: 1000
