#!/usr/bin/python3
"""Nightly records, history, alerts and the self-contained index.html (docs/nightly.md).

    make_index.py record --night N --session S --session-dir DIR --reference CALDIR
                         --selfcal STEPDIR --eval STEPDIR --report STEPDIR --out record.json
                         [--method sre|epipolar] [--compare NAME=STEPDIR ...]
    make_index.py index --night N --thresholds FILE --history history.jsonl
                        --night-out night.json --html index.html --records R.json ...
    make_index.py check-thresholds FILE

Runs under Debian's /usr/bin/python3 (numpy, matplotlib, python3-mrcal, python3-yaml).
Exit codes: 0 ok, 2 input invalid (the message names the file and key), 1 other failure.
Every write is temp + rename, so an interrupted run leaves the previous file whole.
"""
import argparse
import fnmatch
import hashlib
import html
import json
import math
import os
import sys
import urllib.parse

import numpy as np
import yaml

from html_util import fig_to_img, write_atomic  # first: selects matplotlib's Agg backend
from report_inputs import InputError, read_json, read_yaml
from health import (HEALTH_RANGES_M, accepted_flag, depth_health, keep_reference_error_m, read_json_or_none,
                    rig_angles_deg, rig_change)

MAD_TO_SIGMA = 1.4826  # MAD of a normal distribution times this is its sigma
CALS = ["reference", "selfcal", "epipolar", "truth"]


# ---------------------------------------------------------------- geometry


def file_digest(paths):
    h = hashlib.sha256()
    for p in paths:
        with open(p, "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]


# ---------------------------------------------------------------- record


def bin_name(b):
    return f"{b['range_min_m']:g}-{b['range_max_m']:g}m"


def eval_metrics(summary):
    m = {}
    for cal, c in (summary.get("calibrations") or {}).items():
        dy = (c.get("rectification") or {}).get("median_abs_dy_px")
        if dy is not None:
            m[f"rect_median_abs_dy_px.{cal}"] = dy
        for b in (c.get("depth_vs_gnss") or {}).get("bins") or []:
            if not b.get("count") or b.get("bias_m") is None:
                continue
            m[f"depth_bias_m.{cal}.{bin_name(b)}"] = b["bias_m"]
            sigma = math.hypot(b.get("sigma_z_m") or 0.0, b.get("sigma_gnss_m") or 0.0)
            if sigma > 0:
                m[f"depth_bias_sigmas.{cal}.{bin_name(b)}"] = b["bias_m"] / sigma
    return m


def session_source(session_dir):
    try:
        with open(os.path.join(session_dir, "session.yaml")) as f:
            y = yaml.safe_load(f)
        return str(y.get("source", "")) if isinstance(y, dict) else ""
    except (OSError, yaml.YAMLError):
        return ""


def reference_verdict(caldir):
    """The reference's own calibration report (stereocal calibrate's report.html and
    calibration_report.json), when the CALDIR has one: its path and verdict."""
    rep = read_json_or_none(os.path.join(caldir, "calibration_report.json")) or {}
    html_path = os.path.join(os.path.abspath(caldir), "report.html")
    return {"report": html_path if os.path.exists(html_path) else None,
            "verdict": rep.get("pass") if isinstance(rep.get("pass"), bool) else None,
            "verdict_reasons": len((rep.get("verdict") or {}).get("reasons") or [])}


def step_statuses(a, compare):
    steps = {}
    dirs = [("import", a.import_step)] if a.import_step else []
    dirs += [("selfcal", a.selfcal)] + [(f"selfcal_{n}", d) for n, d in compare.items()]
    for name, d in dirs + [("eval", a.eval), ("report", a.report)]:
        steps[name] = read_json_or_none(os.path.join(d, "status.json")) or {
            "status": "failed", "error": f"{d}/status.json missing or unreadable", "exit_code": None}
    return steps


def parse_compare(specs):
    """--compare NAME=STEPDIR: a second selfcal method beside the session's own (method both)."""
    compare = {}
    for spec in specs:
        name, sep, d = spec.partition("=")
        if not sep or not name or not d:
            raise InputError(f"--compare '{spec}': expected NAME=STEPDIR")
        compare[name] = d
    return compare


def selfcal_metrics(ref, step_dir, prefix=""):
    """The rig change of a selfcal step's CALDIR against the reference, and its calibration.json."""
    caldir = os.path.join(step_dir, "caldir")
    metrics = {f"{prefix}{k}": v for k, v in rig_change(ref, rig_angles_deg(caldir)).items()}
    return metrics, read_json_or_none(os.path.join(caldir, "calibration.json")) or {}


def cmd_record(a):
    compare = parse_compare(a.compare)
    steps = step_statuses(a, compare)
    failed = [n for n, s in steps.items() if s.get("status") == "failed"]
    not_ok = [n for n, s in steps.items() if s.get("status") != "ok"]
    first = failed[0] if failed else (not_ok[0] if not_ok else None)
    ref_files = [os.path.join(a.reference, f) for f in ("left.cameramodel", "right.cameramodel")]
    rec = {
        "night": a.night,
        "session": a.session,
        "status": "ok" if not not_ok else "failed",
        "error": steps[first].get("error", "") if first else "",
        "failed_step": first,
        "exit_code": steps[first].get("exit_code") if first else 0,
        "steps": {n: {k: s.get(k) for k in ("status", "exit_code", "seconds")} for n, s in steps.items()},
        "input": a.input_kind,
        "method": a.method,
        "compared": {n: {"accepted": None} for n in compare},
        "source": session_source(a.session_dir),
        "git": "",
        "reference": {"dir": os.path.abspath(a.reference), "sha256": file_digest(ref_files),
                      **reference_verdict(a.reference)},
        "accepted": None,
        "report": None,
        "health": None,
        "metrics": {},
    }
    metrics = {}
    ref = rig_angles_deg(a.reference)
    if steps["selfcal"].get("status") == "ok":
        m, info = selfcal_metrics(ref, a.selfcal)
        metrics.update(m)
        rec["accepted"] = accepted_flag(info)
        rec["git"] = (info.get("software") or {}).get("git") or info.get("software_git") or ""
        rec["health"] = depth_health(m, info, rec["accepted"])
    for name, d in compare.items():
        if steps[f"selfcal_{name}"].get("status") == "ok":
            m, info = selfcal_metrics(ref, d, f"{name}_")
            metrics.update(m)
            rec["compared"][name]["accepted"] = accepted_flag(info)
    truth = os.path.join(a.session_dir, "truth")
    if os.path.exists(os.path.join(truth, "right.cameramodel")):
        for k, v in rig_change(ref, rig_angles_deg(truth)).items():
            metrics[f"truth_{k}"] = v
    if steps["eval"].get("status") == "ok":
        summary = read_json_or_none(os.path.join(a.eval, "out", "summary.json")) or {}
        metrics.update(eval_metrics(summary))
        rec["git"] = rec["git"] or (summary.get("software") or {}).get("git", "")
    if steps["report"].get("status") == "ok":
        rec["report"] = a.report_link or os.path.join(a.report, "report.html")
    rec["metrics"] = {k: metrics[k] for k in sorted(metrics)}
    write_atomic(a.out, json.dumps(rec, indent=2, allow_nan=False) + "\n")
    return 0


# ---------------------------------------------------------------- thresholds


DEFAULT_TREND = {"nights": 7, "min_nights": 3, "robust_z": 4.0, "metrics": [], "mad_floor": {}}


def load_thresholds(path):
    t = read_yaml(path, "thresholds")
    if not isinstance(t, dict) or t.get("format") != "stereocal-nightly-thresholds/1":
        raise InputError(f"{path}: 'format' must be stereocal-nightly-thresholds/1")
    limits = t.get("limits") or {}
    if not isinstance(limits, dict):
        raise InputError(f"{path}: 'limits' must be a map METRIC: LIMIT")
    for k, v in limits.items():
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
            raise InputError(f"{path}: limits.{k}: '{v}' is not a positive number")
    if not isinstance(t.get("require_accepted", True), bool):
        raise InputError(f"{path}: require_accepted must be true or false")
    trend = dict(DEFAULT_TREND)
    trend.update(t.get("trend") or {})
    for k in ("nights", "min_nights"):
        if not isinstance(trend[k], int) or isinstance(trend[k], bool) or trend[k] < 1:
            raise InputError(f"{path}: trend.{k}: '{trend[k]}' is not a positive integer")
    if trend["min_nights"] > trend["nights"]:
        raise InputError(f"{path}: trend.min_nights exceeds trend.nights")
    if not isinstance(trend["robust_z"], (int, float)) or not trend["robust_z"] > 0:
        raise InputError(f"{path}: trend.robust_z: '{trend['robust_z']}' is not a positive number")
    if not isinstance(trend["metrics"], list):
        raise InputError(f"{path}: trend.metrics must be a list of metric names")
    for k, v in (trend["mad_floor"] or {}).items():
        if not isinstance(v, (int, float)) or not v >= 0:
            raise InputError(f"{path}: trend.mad_floor.{k}: '{v}' is not a number >= 0")
    return {"limits": limits, "require_accepted": t.get("require_accepted", True), "trend": trend,
            "health": load_health_limit(path, t.get("health"))}


def load_health_limit(path, h):
    """health: {range_m: R, max_depth_error_m: X}: alert when keeping the reference costs more
    than X m of depth at R m (None: no such alert)."""
    if h is None:
        return None
    if not isinstance(h, dict) or set(h) != {"range_m", "max_depth_error_m"}:
        raise InputError(f"{path}: health must be {{range_m: R, max_depth_error_m: X}}")
    for k, v in h.items():
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
            raise InputError(f"{path}: health.{k}: '{v}' is not a positive number")
    return h


def matching(patterns, key):
    for p in patterns:
        if fnmatch.fnmatchcase(key, p):
            return p
    return None


# ---------------------------------------------------------------- history and alerts


def read_history(path):
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        for i, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except ValueError as e:
                raise InputError(f"{path}:{i}: not a JSON line ({e})") from e
            if not isinstance(r, dict) or "night" not in r or "session" not in r:
                raise InputError(f"{path}:{i}: a history line needs 'night' and 'session'")
            rows.append(r)
    return rows


def upsert(history, records):
    """history with the records replacing the lines of the same night + session."""
    keyed = {(r["night"], r["session"]): r for r in history}
    for r in records:
        keyed[(r["night"], r["session"])] = r
    return [keyed[k] for k in sorted(keyed)]


def robust_stats(values, floor):
    med = float(np.median(values))
    mad = float(np.median(np.abs(np.asarray(values) - med)))
    return med, max(MAD_TO_SIGMA * mad, floor)


def night_values(history, metric):
    """{night: median over the night's ok sessions} for one metric."""
    per = {}
    for r in history:
        v = (r.get("metrics") or {}).get(metric)
        if r.get("status") == "ok" and isinstance(v, (int, float)):
            per.setdefault(r["night"], []).append(v)
    return {n: float(np.median(v)) for n, v in per.items()}


def health_alerts(records, limit):
    alerts = []
    for r in records:
        h = r.get("health")
        # Only an accepted calibration (or one not judged) says what the reference costs.
        if limit is None or r["status"] != "ok" or not h or h.get("accepted") is False:
            continue
        err, sigma = keep_reference_error_m(h, limit["range_m"])
        if err > limit["max_depth_error_m"]:
            alerts.append({"session": r["session"], "kind": "health", "metric": "keep_reference_depth_error_m",
                           "value": err, "limit": limit["max_depth_error_m"], "range_m": limit["range_m"],
                           "message": f"keeping the reference costs {err:.3g} +- {sigma:.2g} m of depth at "
                                      f"{limit['range_m']:g} m (limit {limit['max_depth_error_m']:g} m)"})
    return alerts


def alerts_for(night, records, history, th):
    alerts = []
    for r in records:
        if r["status"] != "ok":
            continue
        if th["require_accepted"] and r.get("accepted") is False:
            alerts.append({"session": r["session"], "kind": "threshold", "metric": "selfcal accepted",
                           "value": False, "limit": True,
                           "message": "selfcal did not accept its calibration (calibration.json: accepted false)"})
        for k, v in r["metrics"].items():
            p = matching(th["limits"], k)
            if p is not None and isinstance(v, (int, float)) and abs(v) > th["limits"][p]:
                alerts.append({"session": r["session"], "kind": "threshold", "metric": k, "value": v,
                               "limit": th["limits"][p],
                               "message": f"|{k}| = {abs(v):.4g} exceeds {th['limits'][p]:g}"})
    alerts += health_alerts(records, th["health"])
    tr = th["trend"]
    for metric in tr["metrics"]:
        earlier = night_values([h for h in history if h["night"] < night], metric)
        window = [earlier[n] for n in sorted(earlier)][-tr["nights"]:]
        if len(window) < tr["min_nights"]:
            continue
        floor = tr["mad_floor"].get(metric, 0.0)
        med, sigma = robust_stats(window, floor)
        for r in records:
            v = r["metrics"].get(metric)
            if r["status"] != "ok" or not isinstance(v, (int, float)) or sigma <= 0:
                continue
            z = (v - med) / sigma
            if abs(z) > tr["robust_z"]:
                alerts.append({"session": r["session"], "kind": "trend", "metric": metric, "value": v,
                               "limit": tr["robust_z"], "median": med, "sigma": sigma, "z": z,
                               "message": f"{metric} = {v:.4g} is {z:+.1f} robust sigmas from the median "
                                          f"{med:.4g} of the last {len(window)} nights (limit {tr['robust_z']:g})"})
    return alerts


# ---------------------------------------------------------------- HTML

CSS = """body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:.5em 0}
td,th{border:1px solid #bbb;padding:3px 7px;font-size:13px;vertical-align:top}th{background:#eee}
.ok{color:#060}.failed{color:#b00;font-weight:bold}.alerts{border:2px solid #b00;background:#fee;padding:.5em 1em}
.calm{border:2px solid #060;background:#efe;padding:.5em 1em}pre{white-space:pre-wrap;margin:0;font-size:12px}
img{max-width:100%}"""


def esc(v):
    return html.escape(str(v), quote=True)


def fmt(v, prec=3):
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "n/a" if not math.isfinite(v) else f"{v:.{prec}f}"
    return esc(v)


def last_line(text):
    lines = [ln for ln in (text or "").splitlines() if ln.strip()]
    return lines[-1] if lines else ""


def href(path, base):
    # Records hold report paths relative to OUT, where index.html is.
    rel = os.path.relpath(path, base) if os.path.isabs(path) else path
    return esc(urllib.parse.quote(rel))


def trend_plots(history, metrics, th):
    import matplotlib.pyplot as plt

    nights = sorted({r["night"] for r in history})
    out = []
    for m in metrics:
        xs, ys = [], []
        for r in history:
            v = (r.get("metrics") or {}).get(m)
            if r.get("status") == "ok" and isinstance(v, (int, float)):
                xs.append(nights.index(r["night"]))
                ys.append(v)
        if not ys:
            continue
        med = night_values(history, m)
        fig, ax = plt.subplots(figsize=(6.4, 2.6))
        ax.plot(xs, ys, "o", ms=4, alpha=0.6, label="sessions")
        mx = [nights.index(n) for n in sorted(med)]
        ax.plot(mx, [med[n] for n in sorted(med)], "-", color="k", lw=1.2, label="night median")
        p = matching(th["limits"], m)
        if p is not None:
            for s in (-1, 1):
                ax.axhline(s * th["limits"][p], color="#b00", ls="--", lw=0.8)
        ax.set_xticks(range(len(nights)))
        ax.set_xticklabels(nights, rotation=30, ha="right", fontsize=7)
        ax.set_title(m, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        out.append(fig_to_img(fig, f"trend of {m}", dpi=80))
    return out


def health_cell(h):
    if not h:
        return "n/a"
    parts = [keep_reference_error_m(h, z) for z in HEALTH_RANGES_M]
    text = " / ".join(f"{e:.2f}&plusmn;{sg:.2f}" for e, sg in parts)
    return text + ("" if h.get("accepted") is not False else "<br>(not accepted)")


INPUT_NOTE = {"bag": "<br><small>(ROS bag)</small>", "kitti": "<br><small>(KITTI drive)</small>"}


def session_table(records, base):
    bins = sorted({k.split(".", 2)[2] for r in records for k in r["metrics"] if k.startswith("depth_bias_m.")},
                  key=lambda b: float(b.split("-")[0]))
    cals = [c for c in CALS if any(f"rect_median_abs_dy_px.{c}" in r["metrics"] for r in records)]
    # A second selfcal method (method both) gets its own rig-change columns beside selfcal's.
    rigs = [""] + sorted({n for r in records for n in (r.get("compared") or {})})
    head = ("<tr><th>session</th><th>status</th><th>method</th>"
            + "".join(f"<th>{esc(p + ' ' if p else '')}yaw change [deg]</th>"
                      f"<th>{esc(p + ' ' if p else '')}focal change L / R [%]</th>" for p in rigs)
            + "".join(f"<th>rect. median |dy| {esc(c)} [px]</th>" for c in cals)
            + "".join(f"<th>depth bias vs GNSS {esc(b)} [m] ({'/'.join(cals)})</th>" for b in bins)
            + f"<th>keep reference: depth error at {'/'.join(f'{z:g}' for z in HEALTH_RANGES_M)} m [m]</th>"
            + "<th>report</th></tr>")
    rows = []
    for r in records:
        m = r["metrics"]
        status = ("<span class='ok'>ok</span>" if r["status"] == "ok" else
                  f"<span class='failed'>failed</span> ({esc(r.get('failed_step'))}, exit "
                  f"{esc(r.get('exit_code'))})<pre>{esc(r.get('error', ''))}</pre>")
        if r.get("accepted") is not None:
            status += f"<br>accepted: {fmt(r['accepted'])}"
        methods = [r.get("method") or "sre"] + sorted(r.get("compared") or {})
        # A recording that did not import never ran a method.
        ran = (r.get("steps") or {}).get("selfcal", {}).get("status") != "skipped"
        cells = [f"<td>{esc(r['session'])}{INPUT_NOTE.get(r.get('input'), '')}</td>", f"<td>{status}</td>",
                 f"<td>{esc(' + '.join(methods)) if ran else '-'}</td>"]
        for p in (f"{n}_" if n else "" for n in rigs):
            cells += [f"<td>{fmt(m.get(p + 'yaw_change_deg'), 4)}</td>",
                      f"<td>{fmt(m.get(p + 'focal_change_left_pct'))} / "
                      f"{fmt(m.get(p + 'focal_change_right_pct'))}</td>"]
        cells += [f"<td>{fmt(m.get(f'rect_median_abs_dy_px.{c}'), 4)}</td>" for c in cals]
        cells += ["<td>" + " / ".join(fmt(m.get(f"depth_bias_m.{c}.{b}"), 2) for c in cals) + "</td>" for b in bins]
        cells.append(f"<td>{health_cell(r.get('health'))}</td>")
        link = f"<a href='{href(r['report'], base)}'>report</a>" if r.get("report") else "-"
        cells.append(f"<td>{link}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def reference_line(records, base):
    """The night's reference calibration(s) with the verdict of their own report."""
    refs = {r["reference"]["dir"]: r["reference"] for r in records if r.get("reference")}
    items = []
    for d, ref in sorted(refs.items()):
        v = ref.get("verdict")
        verdict = ("no calibration report" if v is None else "<span class='ok'>passes its checks</span>" if v
                   else f"<span class='failed'>fails {esc(ref.get('verdict_reasons'))} check(s)</span>")
        link = f" (<a href='{href(ref['report'], base)}'>calibration report</a>)" if ref.get("report") else ""
        items.append(f"<li>{esc(d)}: {verdict}{link}</li>")
    return f"<p>Reference calibration:</p><ul>{''.join(items)}</ul>" if items else ""


def render_index(night, records, history, alerts, th, base):
    failed = [r for r in records if r["status"] != "ok"]
    if alerts or failed:
        items = [f"<li><b>{esc(r['session'])}</b>: session failed in {esc(r.get('failed_step'))}: "
                 f"{esc(last_line(r.get('error')))}</li>" for r in failed]
        items += [f"<li><b>{esc(a['session'])}</b>: {esc(a['kind'])} alert: {esc(a['message'])}</li>" for a in alerts]
        top = f"<div class='alerts'><h2>Alerts, night {esc(night)}</h2><ul>{''.join(items)}</ul></div>"
    else:
        top = f"<div class='calm'><h2>Night {esc(night)}: no alerts, no failed session</h2></div>"
    top += reference_line(records, base)
    tr = th["trend"]
    earlier = []
    for n in sorted({h["night"] for h in history if h["night"] != night}, reverse=True):
        rs = [h for h in history if h["night"] == n]
        earlier.append(f"<h3>Night {esc(n)}</h3>" + session_table(rs, base))
    plots = trend_plots(history, sorted(set(tr["metrics"]) | {"yaw_change_deg", "focal_change_left_pct",
                                                                 "focal_change_right_pct"}), th)
    nights = sorted({h["night"] for h in history})
    body = (f"<h1>stereocal nightly evaluation</h1>{top}"
            f"<h2>Sessions of night {esc(night)} ({len(records)}, {len(failed)} failed)</h2>"
            + session_table(records, base)
            + f"<h2>Trends over {len(nights)} night(s)</h2>"
            f"<p>Trend alert: a session's value more than {tr['robust_z']:g} robust sigmas "
            f"(1.4826 MAD) from the median of the nightly medians of the last {tr['nights']} nights "
            f"(at least {tr['min_nights']} needed). Dashed red: the threshold.</p>"
            + ("".join(plots) if plots else "<p>No values yet.</p>")
            + "".join(earlier))
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>stereocal nightly {esc(night)}</title>"
            f"<style>{CSS}</style></head><body>{body}</body></html>\n")


def cmd_index(a):
    th = load_thresholds(a.thresholds)
    records = [read_json(p, "session record") for p in a.records]
    for p, r in zip(a.records, records):
        if r.get("night") != a.night:
            raise InputError(f"{p}: record of night {r.get('night')}, not {a.night}")
    history = upsert(read_history(a.history), records)
    alerts = alerts_for(a.night, records, history, th)
    base = os.path.dirname(os.path.abspath(a.html))
    write_atomic(a.history, "".join(json.dumps(r, sort_keys=True, allow_nan=False) + "\n" for r in history))
    page = render_index(a.night, records, history, alerts, th, base)
    write_atomic(a.html, page)
    night = {"format": "stereocal-nightly-night/1", "night": a.night,
             "sessions": [{k: r.get(k) for k in ("session", "status", "failed_step", "exit_code", "error")}
                          for r in records],
             "failed": sum(r["status"] != "ok" for r in records), "alerts": alerts}
    night_text = json.dumps(night, indent=2, allow_nan=False) + "\n"
    write_atomic(a.night_out, night_text)
    if a.copy_to:
        for path, text in ((os.path.join(a.copy_to, "nights", a.night, "night.json"), night_text),
                           (os.path.join(a.copy_to, "index.html"), page)):
            if os.path.abspath(path) != os.path.abspath(a.night_out if path.endswith(".json") else a.html):
                os.makedirs(os.path.dirname(path), exist_ok=True)
                write_atomic(path, text)
    print(f"index: {len(records)} sessions, {night['failed']} failed, {len(alerts)} alerts -> {a.html}")
    return 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    for k in ("night", "session", "session-dir", "reference", "selfcal", "eval", "report", "out"):
        r.add_argument(f"--{k}", required=True)
    r.add_argument("--input-kind", default="session", choices=["session", "bag", "kitti"],
                   help="what the night got: a session folder, a ROS bag or a KITTI raw drive")
    r.add_argument("--import", dest="import_step",
                   help="the import step's folder (a raw recording: ROS bag or KITTI drive)")
    r.add_argument("--report-link", help="report.html's path relative to OUT (default: --report's)")
    r.add_argument("--method", default="sre", choices=["sre", "epipolar"],
                   help="the selfcal method of --selfcal")
    r.add_argument("--compare", action="append", default=[],
                   help="NAME=STEPDIR: a second selfcal method's step folder, side by side")
    i = sub.add_parser("index")
    for k in ("night", "thresholds", "history", "night-out", "html"):
        i.add_argument(f"--{k}", required=True)
    i.add_argument("--records", nargs="+", required=True)
    i.add_argument("--copy-to", help="also write index.html and nights/NIGHT/night.json under this folder "
                   "(the outputs themselves may be a storage plugin's local copies)")
    c = sub.add_parser("check-thresholds")
    c.add_argument("file")
    a = ap.parse_args(argv)
    try:
        if a.cmd == "record":
            return cmd_record(a)
        if a.cmd == "index":
            return cmd_index(a)
        load_thresholds(a.file)
        return 0
    except InputError as e:
        print(f"make_index.py: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
