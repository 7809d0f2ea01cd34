# Snakemake profile: a night on a Kubernetes cluster (docs/nightly.md, "Kubernetes"). Every key is
# a snakemake command-line option (snakemake-executor-plugin-kubernetes,
# snakemake-storage-plugin-s3). Use it with
#   stereocal nightly --profile kubernetes ...   (or snakemake --profile workflows/profiles/kubernetes)
# Pods share no file system: every input and output goes through the S3 bucket below, so the
# sessions and the reference must be inside OUT (its local mirror) and be uploaded first.
executor: kubernetes
jobs: 50
latency-wait: 30
retries: 1

# SITE: the bucket (and prefix) holding OUT; credentials come from the environment
# (AWS_ACCESS_KEY_ID / AWS_SECRET_ACCESS_KEY, or SNAKEMAKE_STORAGE_S3_*), never from this file.
default-storage-provider: s3
default-storage-prefix: s3://stereocal-nightly/out
# SITE: for a non-AWS S3 (MinIO, Ceph), the endpoint:
# storage-s3-endpoint-url: https://s3.example.org

# SITE: the image with stereocal, Debian's python3 (numpy, matplotlib, python3-mrcal,
# python3-yaml), the repository's workflows/ and report/, and snakemake 9.27.1 with the s3
# storage plugin (docs/nightly.md says how to build it).
container-image: registry.example.org/stereocal-nightly:0.1.0
kubernetes-namespace: stereocal

# Where the tools are inside the image (these override what stereocal nightly sets).
config:
  - stereocal=/opt/stereocal/bin/stereocal
  - python=/usr/bin/python3
  - report_dir=/opt/stereocal/report

default-resources:
  mem_mb: 1000
  disk_mb: 4000    # pod ephemeral storage: a full-length session is about 0.9 GB

set-threads:
  selfcal: 4
  selfcal_epipolar: 4
  eval: 4

# From the measured peaks (selfcal 955 MB, eval 405 MB, report 252 MB), with headroom (docs/nightly.md, "Measured resources").
set-resources:
  # Raw recordings (ROS bags, KITTI drives) into session folders: one core, streaming.
  import:
    mem_mb: 1000
  selfcal:
    mem_mb: 2000
  selfcal_epipolar:
    mem_mb: 2000
  eval:
    mem_mb: 1000
  report:
    mem_mb: 500
