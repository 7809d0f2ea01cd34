# Snakemake profile: a night on a Slurm cluster (docs/nightly.md, "Slurm"). Every key is a
# snakemake command-line option (snakemake-executor-plugin-slurm). Use it with
#   stereocal nightly --profile slurm ...        (or snakemake --profile workflows/profiles/slurm)
# Needs: the repository, the stereocal build, the sessions, the reference and OUT on a file
# system every node mounts at the same path; Debian's python3 with numpy, matplotlib,
# python3-mrcal and python3-yaml on every node; snakemake (tools/setup.sh's .venv-workflow) on
# the submit host only.
executor: slurm
# Jobs in the queue at once (stereocal nightly --jobs N overrides).
jobs: 50
# Shared file systems (NFS, Lustre) show a job's files on the submit host with a delay.
latency-wait: 60
# A job that died with its node is resubmitted once.
retries: 1

# What every job asks for. SITE: set your partition and account.
default-resources:
  slurm_partition: "normal"
  slurm_account: "stereocal"
  runtime: 30      # minutes
  mem_mb: 1000

# Threads per job: selfcal's feature extraction and eval's SGBM use them.
set-threads:
  selfcal: 4
  selfcal_epipolar: 4
  eval: 4

# Per rule, from the measured peaks (selfcal 955 MB, eval 405 MB, report 252 MB) (docs/nightly.md, "Measured resources"): peak memory with
# headroom, wall time with headroom for slower nodes.
set-resources:
  # Raw recordings (ROS bags, KITTI drives) into session folders: one core, streaming.
  import:
    mem_mb: 1000
    runtime: 30
  selfcal:
    mem_mb: 2000
    runtime: 30
  selfcal_epipolar:
    mem_mb: 2000
    runtime: 30
  eval:
    mem_mb: 1000
    runtime: 30
  report:
    mem_mb: 500
    runtime: 10
