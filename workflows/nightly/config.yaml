# Settings of the nightly workflow (workflows/nightly/Snakefile, docs/nightly.md).
# `stereocal nightly` sets sessions_dir, sessions, reference, night, stereocal, python and
# thresholds on the command line (snakemake --config KEY=VALUE, which overrides this file); the
# other keys are read from here. Running snakemake directly, give at least sessions_dir,
# reference and night. Relative paths are relative to the working directory (--directory OUT).

# Folder holding the day's sessions, one subfolder per session (docs/session-format.md).
# Required.
sessions_dir: ""

# Names of the session subfolders to process. Empty: every non-hidden subfolder of sessions_dir
# (a subfolder without session.yaml is kept and listed as failed).
sessions: []

# The onshore reference CALDIR (docs/formats.md) every selfcal starts at and every eval compares
# with. Required.
reference: ""

# The night, YYYY-MM-DD (UTC). Results go to OUT/nights/<night>/; history.jsonl is keyed by
# night + session. Required.
night: ""

# The stereocal binary. On a cluster it must be at this path on every node (or in the image).
stereocal: stereocal

# Python for run_step.py and report/make_index.py: Debian's python3 with numpy, matplotlib,
# python3-mrcal and python3-yaml (never the workflow venv's python).
python: /usr/bin/python3

# Folder with make_index.py. Empty: the repository's report/ next to workflows/.
report_dir: ""

# Alert thresholds and trend settings. Empty: workflows/nightly/thresholds.yaml.
thresholds: ""

# The self-calibration method per session: auto (SRE where the session has navigation,
# nav0/data.csv; the epipolar method, `selfcal --method epipolar`, where it has none), sre,
# epipolar, or both (SRE and the epipolar method side by side: evaluated as calibrations `selfcal`
# and `epipolar`, the epipolar rig change as epipolar_* metrics; a session without navigation gets
# the epipolar method only). A session without navigation fails only with `sre`.
method: auto

# Stereo pairs used by selfcal (the first N; 0: all). Short test sessions use all of theirs.
selfcal_frames: 0

# Extra `stereocal selfcal` options, e.g. ["--features", "akaze"]. With method `both` they go to
# both methods, so only options both honour (selfcal refuses, exit 2, an option of the other
# method: docs/selfcal.md "Options per method").
selfcal_args: []

# Stereo pairs evaluated per calibration (evenly spaced; 0: all). SGBM and the ground truth
# dominate eval's time; 6 pairs give the rectification and disparity figures (docs/nightly.md).
eval_frames: 6

# Extra `stereocal eval` options, e.g. ["--num-disparities", "128"].
eval_args: []

# Threads per job (selfcal's feature threads; OpenCV's parallel loops in eval). Cluster
# profiles override them with set-threads.
threads:
  selfcal: 2
  eval: 2
