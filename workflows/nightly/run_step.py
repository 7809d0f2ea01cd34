#!/usr/bin/python3
"""Runs one per-session step of the nightly workflow and records how it ended.

    run_step.py --step NAME --dir STEPDIR [--threads N] [--needs STEPDIR ...]
                [--cal-if-ok NAME=STEPDIR ...] -- COMMAND ...

STEPDIR is the rule's directory() output. The command's stdout+stderr go to STEPDIR/log.txt and
STEPDIR/status.json says {"step", "status": "ok"|"failed"|"skipped", "exit_code", "error",
"command", "seconds"}. The script exits 0 whenever it could write the status, so Snakemake keeps
the folder: a failed rule's outputs are deleted by Snakemake, and the nightly index must still list
the session with its error. A step whose --needs folder did not end "ok" is "skipped" (the first
failure stays the session's error). --cal-if-ok appends `--cal NAME=STEPDIR/caldir` to the command
when that step succeeded (the evaluation then covers the self-calibration too).

Standard library only (runs under /usr/bin/python3 on every node).
"""
import argparse
import json
import os
import subprocess
import sys
import time

ERROR_LINES = 12  # the tail of the log kept as the error text


def read_status(step_dir):
    try:
        with open(os.path.join(step_dir, "status.json")) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        return {"status": "failed", "error": f"{step_dir}/status.json: unreadable ({e})"}


def write_json_atomic(path, obj):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def error_text(log_path):
    """The last lines that look like errors, else the log's tail."""
    try:
        with open(log_path, errors="replace") as f:
            lines = [ln.rstrip() for ln in f.read().replace("\r", "\n").split("\n") if ln.strip()]
    except OSError:
        return ""
    marked = [ln for ln in lines if "error" in ln.lower() or "failed" in ln.lower()]
    return "\n".join((marked or lines)[-ERROR_LINES:])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--step", required=True)
    ap.add_argument("--dir", required=True, help="the rule's output folder")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--needs", action="append", default=[], help="step folder that must be ok")
    ap.add_argument("--cal-if-ok", action="append", default=[], help="NAME=STEPDIR")
    ap.add_argument("--ok-exit", type=int, action="append", default=[],
                    help="an exit code that still means the step finished (eval's 3: a calibration "
                         "missed eval's own thresholds; the night's alerts come from its thresholds "
                         "file, and the reference is expected to miss them at sea)")
    ap.add_argument("command", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not cmd:
        ap.error("no command after --")
    os.makedirs(a.dir, exist_ok=True)
    status = {"step": a.step, "status": "ok", "exit_code": 0, "error": "", "command": cmd, "seconds": 0.0}
    for need in a.needs:
        s = read_status(need)
        if s.get("status") != "ok":
            status.update(status="skipped", exit_code=None,
                          error=f"not run: step {s.get('step', os.path.basename(need))} did not succeed")
            write_json_atomic(os.path.join(a.dir, "status.json"), status)
            return 0
    for spec in a.cal_if_ok:
        name, _, step_dir = spec.partition("=")
        if read_status(step_dir).get("status") == "ok":
            cmd += ["--cal", f"{name}={os.path.join(step_dir, 'caldir')}"]
    status["command"] = cmd
    env = dict(os.environ)
    # OpenCV's parallel loops (SGBM, remap) use every core unless told; a cluster job has N.
    env["OPENCV_FOR_THREADS_NUM"] = str(max(1, a.threads))
    log_path = os.path.join(a.dir, "log.txt")
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()
        try:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
        except OSError as e:
            log.write(f"{cmd[0]}: cannot start: {e}\n")
            rc = 127
    status["seconds"] = round(time.monotonic() - t0, 3)
    if rc != 0 and rc in a.ok_exit:
        status.update(exit_code=rc, quality_failed=True)
    elif rc != 0:
        status.update(status="failed", exit_code=rc,
                      error=error_text(log_path) or f"{cmd[0]} exited with {rc}")
        if rc < 0:
            status["error"] += f"\n(killed by signal {-rc})"
    write_json_atomic(os.path.join(a.dir, "status.json"), status)
    return 0


if __name__ == "__main__":
    sys.exit(main())
