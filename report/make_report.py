#!/usr/bin/python3
"""Self-contained HTML report from a `stereocal eval` folder (summary.json, CSVs, PFM/PNG files).

Runs under Debian's /usr/bin/python3 with numpy, matplotlib and python3-jsonschema. summary.json
is validated against docs/schemas/summary.schema.json on read, and only the keys described there
are used. Every plot carries its units and thresholds. Exit codes: 0 ok, 2 input missing or
invalid (no summary.json, or one that does not match the schema: the file and the path of the
first error are named), 1 other failure.

    make_report.py --eval EVAL_DIR --out report.html [--schema summary.schema.json]
"""
import argparse
import html
import json
import os
import sys

from html_util import fig_to_img, fmt, page, write_atomic  # first: selects matplotlib's Agg backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from health import keep_reference_error_m  # noqa: E402

ORDER = ["reference", "selfcal", "sre", "epipolar", "truth"]
SCHEMA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "schemas",
                      "summary.schema.json")


def read_pfm(path):
    """PFM (Pf, one channel), returned with row 0 = top image row."""
    with open(path, "rb") as f:
        kind = f.readline().strip()
        if kind != b"Pf":
            raise ValueError(f"{path}: not a one-channel PFM")
        line = f.readline()
        while line.startswith(b"#"):
            line = f.readline()
        w, h = (int(v) for v in line.split())
        scale = float(f.readline())
        dtype = "<f4" if scale < 0 else ">f4"
        data = np.frombuffer(f.read(w * h * 4), dtype=dtype).reshape(h, w)
    return np.flipud(data).astype(np.float64)


def read_csv(path):
    """CSV with a '#' header line; returns (column names, list of rows as strings)."""
    with open(path) as f:
        lines = [ln.rstrip("\n") for ln in f if ln.strip()]
    if not lines:
        return [], []
    header = [c.strip() for c in lines[0].lstrip("#").split(",")]
    rows = [ln.split(",") for ln in lines[1:]]
    return header, rows


def numeric(rows, col):
    out = []
    for r in rows:
        try:
            out.append(float(r[col]))
        except (ValueError, IndexError):
            out.append(float("nan"))
    return np.array(out, dtype=float)


def cal_names(summary):
    names = list(summary.get("calibrations", {}).keys())
    return sorted(names, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))


def section_summary(summary, names):
    th = summary["thresholds"]
    rows = []
    focus = set()
    for n in names:
        c = summary["calibrations"][n]
        pd = c.get("projection_diff_to_truth") or {}
        if pd:
            focus.add(focus_text(pd.get("left")))
        rect = c.get("rectification") or {}
        disp = c.get("disparity") or {}
        dep = c.get("depth_vs_gnss") or {}
        rows.append(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td><td>{}</td><td class='{}'>{}</td></tr>".format(
                html.escape(n),
                fmt((pd.get("left") or {}).get("median_px"), " px", 4),
                fmt((pd.get("right") or {}).get("median_px"), " px", 4),
                fmt(rect.get("median_abs_dy_px"), " px", 4),
                fmt(rect.get("signed_median_dy_px"), " px", 4),
                fmt(rect.get("true_median_abs_dy_px"), " px", 4),
                fmt(rect.get("matches"), "", 0),
                fmt(disp.get("bad2_pct"), " %", 2),
                fmt(disp.get("avgerr_px"), " px", 3),
                fmt(dep.get("frames"), "", 0),
                "pass" if c.get("pass") else "fail",
                "pass" if c.get("pass") else "FAIL",
            )
        )
    return (
        "<h2>Summary</h2><table><tr><th>calibration</th><th>proj. diff to truth, left median "
        "(rotation fitted {})</th>"
        "<th>right median</th><th>rect. median |dy| (threshold {})</th><th>signed median dy</th>"
        "<th>true median |dy| (geometry)</th><th>matches</th><th>bad-2 (all)</th><th>avgerr</th>"
        "<th>depth frames</th><th>result</th></tr>{}</table>".format(
            html.escape(", ".join(sorted(focus)) or "-"),
            fmt(th.get("rect_median_abs_dy_px"), " px", 3), "".join(rows)
        )
    )


def is_selfcal(c):
    return "accepted" in c or c.get("method") in ("sre", "epipolar")


def reference_verdict(summary):
    """The reference CALDIR's own calibration report (calibration_report.json, written by
    stereocal calibrate), named with its verdict when the CALDIR has one."""
    ref = summary["calibrations"].get("reference") or {}
    path = os.path.join(ref.get("dir", ""), "calibration_report.json")
    if not ref.get("dir") or not os.path.exists(path):
        return ""
    try:
        with open(path) as f:
            rep = json.load(f)
        ok, reasons = bool(rep["pass"]), rep["verdict"]["reasons"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        return f"<p class='fail'>Reference calibration report {html.escape(path)} unreadable: {html.escape(str(e))}</p>"
    first = f": {html.escape(reasons[0]['message'])}" + (f" (and {len(reasons) - 1} more)" if len(reasons) > 1 else "")
    return (f"<p>Reference calibration's own verdict: <b class='{'pass' if ok else 'fail'}'>"
            f"{'pass' if ok else 'FAIL'}</b>{'' if ok else first} "
            f"(<a href='file://{html.escape(os.path.join(ref['dir'], 'report.html'))}'>its calibration report</a>, "
            f"{html.escape(path)}).</p>")


def checked_error(e, unit):
    """One calibration's error as an independent check measured it (or why not)."""
    if not e or not e.get("measured"):
        return html.escape((e or {}).get("note") or "not measured")
    digits = 2 if unit == "%" else 4
    return f"{e['error']:+.{digits}f} &plusmn; {e['sigma']:.{digits}f} {html.escape(unit)}"


def selfcal_checks_table(cals, names):
    """calibration.json acceptance.checks (selfcal/independent_check.h): what an independent
    reference (LiDAR, the navigation on held-out pairs) says of the initial and the new
    calibration, and the quantities no check decided."""
    rows, untested = [], []
    for n in names:
        a = cals[n].get("acceptance") or {}
        if not is_selfcal(cals[n]):
            continue
        for c in a.get("checks") or []:
            cls = {"contradicts": "fail", "agrees": "pass"}.get(c["verdict"], "")
            rows.append("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:g} {}</td>"
                        "<td class='{}'>{}</td><td style='text-align:left'>{}</td></tr>".format(
                            html.escape(n), html.escape(c["name"]), html.escape(c["quantity"]),
                            checked_error(c.get("initial"), c["unit"]), checked_error(c.get("new"), c["unit"]),
                            c["tolerance"], html.escape(c["unit"]), cls, html.escape(c["verdict"]),
                            html.escape(c["measures"])))
        if a.get("untested"):
            untested.append(f"{html.escape(n)}: the acceptance did not test "
                            f"{html.escape(' or '.join(a['untested']))} (no decisive independent check)")
    if not rows and not untested:
        return ""
    note = "".join(f"<p class='fail'>{u}</p>" for u in untested)
    table = ("<table><tr><th>calibration</th><th>check</th><th>quantity</th><th>initial error</th>"
             "<th>new error</th><th>tolerance</th><th>verdict</th><th>what it measures</th></tr>"
             f"{''.join(rows)}</table>") if rows else ""
    return ("<h3>Independent checks of depth scale and yaw</h3><p>Errors against a reference the "
            "solve did not optimise (depth scale: 100 (Z_check / Z_stereo - 1) %; yaw: calibration "
            "minus check; baseline scale: navigation against the baseline). A change a check "
            "contradicts is not accepted; a check whose 1-sigma exceeds the tolerance cannot decide."
            f"</p>{table}{note}")


def section_selfcal(summary, names):
    cals = summary["calibrations"]
    rows = []
    for n in names:
        c = cals[n]
        if not is_selfcal(c):
            continue
        a = c.get("acceptance") or {}
        verdict = {True: "accepted", False: "not accepted"}.get(c.get("accepted"), "no verdict")
        h = a.get("held_out") or {}
        reasons = "; ".join(a.get("reasons") or []) or "-"
        rows.append("<tr><td>{}</td><td>{}</td><td class='{}'>{}</td><td>{}</td><td>{}</td><td>{}</td>"
                    "<td style='text-align:left'>{}</td></tr>".format(
                        html.escape(n), html.escape(str(c.get("method"))),
                        "pass" if c.get("accepted") else "fail", verdict,
                        fmt(h.get("initial_median_px"), " px", 4), fmt(h.get("new_median_px"), " px", 4),
                        fmt(h.get("z"), "", 1), html.escape(reasons)))
    if not rows:
        return ""
    checks = selfcal_checks_table(cals, names)
    comp = "".join("<tr><td>{}</td><td>{}</td><td>{}</td></tr>".format(
        html.escape(f), html.escape(best), ", ".join(f"{html.escape(n)} {v:.4f}" for n, v in vals.items()))
        for f, best, vals in ((c["figure"], c["closer"], c["distance_to_truth"])
                              for c in summary.get("closer_to_truth", [])))
    return ("<h2>Self-calibrations: do-no-harm test</h2><p>On stereo pairs held back from the solve, "
            "the new calibration must lower the coplanarity residual significantly and no parameter "
            "may move beyond what the data support; otherwise the initial calibration stays the "
            "recommendation.</p><table><tr><th>calibration</th><th>method</th><th>verdict</th>"
            "<th>held-out median |r|, initial</th><th>new</th><th>paired z</th><th>reasons</th></tr>"
            "{}</table>".format("".join(rows)) + checks +
            ("<h3>Which self-calibration is closer to truth</h3><table><tr><th>figure</th>"
             "<th>closer</th><th>distance to truth</th></tr>{}</table>".format(comp) if comp else ""))


def section_health(summary):
    """What keeping the reference instead of each self-calibration costs in depth
    (summary.json "health", computed by report/health.py)."""
    health = summary.get("health") or {}
    if not health:
        return ""
    ranges = next(iter(health.values()))["ranges_m"]
    rows = []
    for name, h in sorted(health.items()):
        parts = [keep_reference_error_m(h, z) for z in h["ranges_m"]]
        cells = "".join(f"<td>{e:.2f} &plusmn; {sg:.2f}</td>" for e, sg in parts)
        verdict = {True: "accepted", False: "not accepted"}.get(h.get("accepted"), "no verdict")
        rows.append(f"<tr><td>{html.escape(name)}</td><td>{verdict}</td>"
                    f"<td>{h['yaw_change_rad'] * 1e3:.3f} &plusmn; {h['yaw_sigma_rad'] * 1e3:.3f}</td>"
                    f"<td>{h['focal_scale_change'] * 100:.3f} &plusmn; {h['focal_scale_sigma'] * 100:.3f}</td>"
                    f"{cells}</tr>")
    head = "".join(f"<th>depth error at {z:g} m [m]</th>" for z in ranges)
    return ("<h2>Health: what keeping the reference costs in depth</h2><p>The self-calibration's "
            "change against the reference, with its 1-sigma, as a depth error if the reference were "
            "kept: the rotation part Z&sup2; |yaw change| / baseline plus the focal part Z |common "
            "focal scale change| (their signs depend on the side of the scene, so the sum is the "
            "bound; the sigmas added in quadrature). For the epipolar method the left focal length is held, so its focal part "
            "is the right camera's half of the ratio change.</p><table><tr><th>calibration</th><th>verdict</th>"
            "<th>yaw change [mrad]</th><th>common focal scale change [%]</th>"
            f"{head}</tr>{''.join(rows)}</table>")


def section_parameters(eval_dir, names):
    path = os.path.join(eval_dir, "parameters.json")
    if not os.path.exists(path):
        return "<h2>Parameters</h2><p>parameters.json missing.</p>"
    with open(path) as f:
        params = json.load(f)
    order = []
    for n in names:
        for r in params.get(n, []):
            if r["name"] not in order:
                order.append(r["name"])
    table = {n: {r["name"]: r for r in params.get(n, [])} for n in names}
    head = "".join(f"<th>{html.escape(n)} (value &plusmn; 1-sigma)</th>" for n in names)
    if "truth" in names:
        head += "".join(f"<th>{html.escape(n)} &minus; truth</th>" for n in names if n != "truth")
    body = []
    for p in order:
        cells = []
        for n in names:
            r = table[n].get(p)
            if r is None:
                cells.append("<td>-</td>")
            else:
                s = r.get("sigma")
                cells.append(f"<td>{r['value']:.6g}" + (f" &plusmn; {s:.2g}" if s is not None else "") + "</td>")
        if "truth" in names:
            t = table["truth"].get(p)
            for n in names:
                if n == "truth":
                    continue
                r = table[n].get(p)
                if r is None or t is None:
                    cells.append("<td>-</td>")
                else:
                    d = r["value"] - t["value"]
                    s = r.get("sigma")
                    flag = " class='fail'" if s and abs(d) > 3 * s else ""
                    cells.append(f"<td{flag}>{d:+.4g}" + (f" ({d / s:+.1f} sigma)" if s else "") + "</td>")
        body.append(f"<tr><td>{html.escape(p)}</td>{''.join(cells)}</tr>")
    return (
        "<h2>Parameters</h2><p>Intrinsics in mrcal order (px for fx fy cx cy, unitless distortion); "
        "extrinsics right_from_left as a rotation vector (deg) and translation (m). 1-sigma from "
        "calibration.json where the calibration reports it; differences beyond 3 sigma in red.</p>"
        f"<table><tr><th>parameter</th>{head}</tr>{''.join(body)}</table>"
    )


def focus_text(pd):
    """The radius of a projection difference's implied-rotation fit, as the report prints it."""
    r = (pd or {}).get("focus_radius_px")
    return "whole imager" if r is None else f"within {r:.1f} px of the imager centre"


def section_projection_diff(eval_dir, names, summary):
    cells = []
    focus = set()
    for n in names:
        for side in ("left", "right"):
            path = os.path.join(eval_dir, f"projdiff_{n}_{side}.csv")
            if not os.path.exists(path) or n == "truth":
                continue
            pd = (summary["calibrations"][n].get("projection_diff_to_truth") or {}).get(side)
            focus.add(focus_text(pd))
            _, rows = read_csv(path)
            u, v, d = numeric(rows, 0), numeric(rows, 1), numeric(rows, 2)
            gw = len(np.unique(u))
            gh = len(np.unique(v))
            grid = d.reshape(gh, gw)
            fig, ax = plt.subplots(figsize=(5.2, 4.0))
            vmax = max(np.nanpercentile(d, 95) if np.isfinite(d).any() else 0.01, 0.01)
            cmap = plt.get_cmap("turbo").copy()
            cmap.set_bad("black")
            im = ax.imshow(np.ma.masked_invalid(grid), extent=[u.min(), u.max(), v.max(), v.min()],
                           cmap=cmap, vmin=0, vmax=vmax, aspect="equal")
            fig.colorbar(im, ax=ax, label="|dq| [px]")
            ax.set_xlabel("u [px]")
            ax.set_ylabel("v [px]")
            ax.set_title(f"{n} {side} vs truth: median {np.nanmedian(d):.4f} px, "
                         f"p95 {np.nanpercentile(d, 95):.4f} px\n(implied rotation fitted "
                         f"{focus_text(pd)}; colour 0..p95)", fontsize=9)
            cells.append(fig_to_img(fig, f"projection difference {n} {side}"))
    if not cells:
        return "<h2>Projection difference to truth</h2><p>No truth calibration in this session.</p>"
    return ("<h2>Projection difference to truth</h2><p>mrcal's method: grid unprojected with the "
            "truth model, implied rotation fitted " + html.escape(", ".join(sorted(focus))) +
            " (mrcal.projection_diff's default without uncertainties: min(W, H) / 6), projected "
            "with the calibration; |dq| in pixels.</p><div class='row'>" + "".join(cells) + "</div>")


def section_rectification(eval_dir, names, summary):
    th = summary.get("thresholds", {}).get("rect_median_abs_dy_px", 0.05)
    data = {}
    for n in names:
        path = os.path.join(eval_dir, f"rect_dy_{n}.csv")
        if os.path.exists(path):
            _, rows = read_csv(path)
            data[n] = (numeric(rows, 0), numeric(rows, 1), numeric(rows, 3))
    if not data:
        return "<h2>Rectification</h2><p>No match data.</p>"
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.2))
    bins = np.linspace(-1.0, 1.0, 81)
    for n, (_, _, dy) in data.items():
        med = np.nanmedian(np.abs(dy)) if len(dy) else float("nan")
        axes[0].hist(np.clip(dy, -1, 1), bins=bins, histtype="step", linewidth=1.5,
                     label=f"{n}: median |dy| {med:.4f} px (n={len(dy)})")
        axes[1].scatter(data[n][1], np.clip(dy, -1, 1), s=3, alpha=0.4, label=n)
    axes[0].axvline(-th, color="k", linestyle="--", linewidth=0.8)
    axes[0].axvline(th, color="k", linestyle="--", linewidth=0.8, label=f"+-{th} px threshold (median |dy|)")
    axes[0].set_xlabel("vertical disparity dy = y_left - y_right [px] (clipped to +-1)")
    axes[0].set_ylabel("matches")
    axes[0].set_title("dy of sub-pixel refined SIFT matches in the rectified pair", fontsize=10)
    axes[0].legend(fontsize=8)
    axes[1].axhline(th, color="k", linestyle="--", linewidth=0.8)
    axes[1].axhline(-th, color="k", linestyle="--", linewidth=0.8)
    axes[1].set_ylim(-1, 1)
    axes[1].set_xlabel("image row y [px]")
    axes[1].set_ylabel("dy [px]")
    axes[1].set_title(f"dy vs row (a trend = tilt or scale error); dashed: +-{th} px", fontsize=10)
    axes[1].legend(fontsize=8, markerscale=4)
    img = fig_to_img(fig, "rectification dy")
    polys = []
    for n in names:
        r = (summary["calibrations"][n].get("rectification") or {})
        p = r.get("poly_dy") or []
        if p:
            polys.append(f"<tr><td>{html.escape(n)}</td>" + "".join(f"<td>{c:+.4f}</td>" for c in p) +
                         f"<td>{fmt(r.get('poly_rms_px'), ' px', 4)}</td><td>{fmt(r.get('rms_dy_px'), ' px', 4)}</td>"
                         f"<td>{fmt(r.get('frac_dy_ge_1px'), '', 4)}</td></tr>")
    table = ("<table><tr><th>calibration</th><th>c0</th><th>c1 x</th><th>c2 y</th><th>c3 xy</th><th>c4 x^2</th>"
             "<th>c5 y^2</th><th>systematic RMS</th><th>RMS dy (|dy|&lt;5 px)</th><th>fraction |dy| &ge; 1 px</th></tr>"
             + "".join(polys) + "</table>") if polys else ""
    return ("<h2>Rectification</h2><p>OpenCV stereoRectify with each calibration; SIFT matches (ratio "
            "test, coarse |dy| bound only) refined by Lucas-Kanade in the rectified pair. Polynomial fit "
            "of dy over the image (x, y normalised to [-1, 1]) in px.</p>" + img + table)


def section_disparity(eval_dir, names, summary):
    maps = []
    for n in names:
        p = os.path.join(eval_dir, f"disparity_{n}.pfm")
        if os.path.exists(p):
            maps.append((n, read_pfm(p)))
    gt = None
    for n in names:
        p = os.path.join(eval_dir, f"disparity_gt_{n}.pfm")
        if os.path.exists(p):
            gt = (n, read_pfm(p))
            break
    if not maps:
        return "<h2>Disparity</h2><p>No disparity maps.</p>"
    panels = maps + ([("ground truth (" + gt[0] + " rectification)", gt[1])] if gt else [])
    ref = [gt[1]] if gt else [m for _, m in maps]
    vals = np.concatenate([m[np.isfinite(m)] for m in ref if np.isfinite(m).any()] or [np.array([1.0])])
    vmax = max(float(np.percentile(vals, 99)), 1.0)  # ground truth's range, not SGBM outliers
    cmap = plt.get_cmap("turbo").copy()
    cmap.set_bad("black")
    ncol = len(panels)
    fig, axes = plt.subplots(1, ncol, figsize=(5.0 * ncol, 4.4))
    axes = np.atleast_1d(axes)
    im = None
    for ax, (n, m) in zip(axes, panels):
        im = ax.imshow(np.ma.masked_invalid(m), cmap=cmap, vmin=0, vmax=vmax)
        dens = 100.0 * np.isfinite(m).mean()
        ax.set_title(f"{n}\n(valid {dens:.1f} % of pixels; invalid black)", fontsize=9)
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
    fig.colorbar(im, ax=list(axes), label="disparity [px]", shrink=0.8)
    return ("<h2>Disparity</h2><p>OpenCV StereoSGBM on each calibration's rectified pair (same frame); "
            "turbo colour map, invalid black.</p>" + fig_to_img(fig, "disparity maps") + disparity_table(names, summary))


def disparity_table(names, s):
    rows = []
    cols = [("bad0_5_pct", " %", 2), ("bad1_pct", " %", 2), ("bad2_pct", " %", 2), ("bad4_pct", " %", 2),
            ("d1_pct", " %", 2), ("avgerr_px", " px", 3), ("rms_px", " px", 3), ("a90_px", " px", 2),
            ("density_pct", " %", 2), ("gt_pixels", "", 0)]
    for n in names:
        d = s["calibrations"][n].get("disparity")
        if not d:
            continue
        # One row per mask (all, textured, target).
        for mask, m in d["masks"].items():
            rows.append(f"<tr><td>{html.escape(n)}</td><td>{html.escape(mask)}</td>" + "".join(
                f"<td>{fmt(m.get(k), u, p)}</td>" for k, u, p in cols) + f"<td>{fmt(d.get('frames'), '', 0)}</td></tr>")
    if not rows:
        return "<p>No ground-truth disparity (no truth depth in this session).</p>"
    return ("<table><tr><th>calibration</th><th>mask</th><th>bad-0.5</th><th>bad-1</th><th>bad-2</th><th>bad-4</th>"
            "<th>D1</th><th>avgerr</th><th>rms</th><th>A90</th><th>density</th><th>gt pixels</th><th>frames</th></tr>"
            + "".join(rows) +
            "</table><p>bad-N, D1: percent of ground-truth pixels with |d - d_gt| &gt; N px (D1: &gt; 3 px and "
            "&gt; 5 %), invalid estimates counted as bad; avgerr, rms and A90 over pixels with an estimate. Masks: "
            "all = every ground-truth pixel (sea included); textured = ground truth with local texture in the "
            "columns SGBM searches; target = the target boat's pixels (docs/evaluation-notes.md).</p>")


def section_depth(eval_dir, names, summary):
    if not summary.get("depth_available", False):
        return ("<h2>Depth against the target's GNSS</h2><p class='fail'>Not evaluated: "
                + html.escape(summary.get("depth_note", "no target data")) + ".</p>")
    sigma_d = summary.get("thresholds", {}).get("sigma_d_px", 0.25)
    fig, ax = plt.subplots(figsize=(10, 4.6))
    any_pts = False
    zmax = 10.0
    gnss = []
    for n in names:
        for prefix, marker, what in (("depth_", "o", "vs GNSS"), ("depth_truthpose_", "x", "vs true hull pose")):
            path = os.path.join(eval_dir, f"{prefix}{n}.csv")
            if not os.path.exists(path):
                continue
            header, rows = read_csv(path)
            rows = [r for r in rows if len(r) >= 16 and r[15].strip() == ""]
            if not rows:
                continue
            z, e, sg = numeric(rows, 2), numeric(rows, 4), numeric(rows, 7)
            ax.plot(z, e, marker, markersize=5, label=f"{n} {what} ({len(z)} frames)")
            zmax = max(zmax, float(np.nanmax(z)))
            if prefix == "depth_":
                gnss.extend(list(sg))
            any_pts = True
    if not any_pts:
        plt.close(fig)
        return ("<h2>Depth against the target's GNSS</h2><p>The target was not measured in any evaluated "
                "frame (see the depth CSV notes).</p>" + depth_table(names, summary))
    c = next(iter(summary["calibrations"].values()))
    f_px = c.get("rectified", {}).get("f_px", 1238.0)
    b_m = c.get("rectified", {}).get("baseline_m", 1.8)
    xmax = zmax * 1.3
    zz = np.linspace(0, xmax, 200)
    sz = zz ** 2 / (f_px * b_m) * sigma_d
    sgn = float(np.nanmedian(gnss)) if gnss else 0.0
    band = np.hypot(sz, sgn)
    ax.fill_between(zz, -band, band, color="grey", alpha=0.25,
                    label=f"1 sigma: sigma_Z = Z^2/(fB) sigma_d (sigma_d {sigma_d} px) + GNSS {sgn:.2f} m")
    ax.plot(zz, sz, color="tab:red", linewidth=0.8, label="+-sigma_Z alone (true-pose points)")
    ax.plot(zz, -sz, color="tab:red", linewidth=0.8)
    ax.plot(zz, 2 * band, "k--", linewidth=0.8, label="2 sigma")
    ax.plot(zz, -2 * band, "k--", linewidth=0.8)
    ax.axhline(0, color="k", linewidth=0.5)
    for edge in (25, 50, 100, 200):
        if edge < xmax:
            ax.axvline(edge, color="grey", linewidth=0.5, linestyle=":")
    ax.set_xlim(0, xmax)
    ax.set_xlabel("range to the hull (GNSS + hull model) [m]")
    ax.set_ylabel("stereo depth - GNSS depth [m]")
    ax.set_title("Target boat depth error vs range (bins 0-25-50-100-200 m dotted)", fontsize=10)
    plotted = (abs(v) * 1.2 for line in ax.get_lines() for v in np.atleast_1d(line.get_ydata()) if np.isfinite(v))
    lim = max(float(np.nanmax(2.5 * band)), 0.5, *plotted)
    ax.set_ylim(-lim, lim)
    ax.legend(fontsize=8)
    return ("<h2>Depth against the target's GNSS</h2><p>Median of per-pixel stereo depth minus the depth of "
            "the hull box (placed from the antenna position, antenna offset and course over ground) over the "
            "target's region; docs/evaluation-notes.md.</p>" + fig_to_img(fig, "depth error vs range")
            + depth_table(names, summary))


def depth_table(names, summary):
    rows = []
    for n in names:
      for key, what in (("depth_vs_gnss", "GNSS"), ("depth_vs_truth_target", "true hull pose")):
        d = summary["calibrations"][n].get(key) or {}
        for b in d.get("bins", []):
            if not b.get("count"):
                continue
            ok = b.get("within_2sigma") and b.get("unbiased_1sigma")
            rows.append(
                f"<tr><td>{html.escape(n)} vs {what}</td><td>{b['range_min_m']:.0f}-{b['range_max_m']:.0f} m</td>"
                f"<td>{b['count']}</td><td>{fmt(b.get('bias_m'), ' m')}</td><td>{fmt(b.get('median_abs_error_m'), ' m')}</td>"
                f"<td>{fmt(b.get('p95_abs_error_m'), ' m')}</td><td>{fmt(b.get('sigma_z_m'), ' m')}</td>"
                f"<td>{fmt(b.get('sigma_gnss_m'), ' m')}</td><td class='{'pass' if ok else 'fail'}'>{'pass' if ok else 'FAIL'}</td></tr>")
    if not rows:
        return ""
    return ("<table><tr><th>calibration</th><th>range bin</th><th>frames</th><th>bias</th><th>median |error|</th>"
            "<th>p95 |error|</th><th>sigma_Z at bin median</th><th>GNSS sigma</th>"
            "<th>median |e| &le; 2 sigma and |bias| &le; 1 sigma</th></tr>" + "".join(rows) + "</table>")


def section_depth_lidar(names, summary):
    """Stereo depth against sparse LiDAR depth (sessions with lidar0/): ratio per range bin and fit."""
    lidar = {n: summary["calibrations"][n].get("depth_vs_lidar") for n in names}
    lidar = {n: lid for n, lid in lidar.items() if lid}
    if not lidar:
        return ""
    fig, ax = plt.subplots(figsize=(10, 4.6))
    for n, lid in lidar.items():
        bins = [b for b in lid["ratio_bins"] if b["count"] and b["median_ratio"] is not None]
        if not bins:
            continue
        z = np.array([b["median_range_m"] for b in bins], dtype=float)
        r = np.array([b["median_ratio"] for b in bins], dtype=float)
        # 1.253 sigma / sqrt(n): the standard error of a median.
        err = np.array([1.253 * (b["spread_ratio"] or 0.0) / np.sqrt(b["count"]) for b in bins])
        line = ax.errorbar(z, r, yerr=err, marker="o", markersize=4, linestyle="none", label=f"{n} (bin medians)")
        fit = lid["fit"]
        c = summary["calibrations"][n]["rectified"]
        if fit["ok"]:
            # The model at each bin of the fit: s (1 + delta g / d), g the bin's yaw gain.
            inside = [b for b in bins if fit["range_min_m"] <= b["range_min_m"] and b["range_max_m"] <= fit["range_max_m"]]
            zz = np.array([b["median_range_m"] for b in inside], dtype=float)
            gg = np.array([b["mean_yaw_gain"] for b in inside], dtype=float)
            ax.plot(zz, fit["s"] * (1 + fit["delta_px"] * gg * zz / (c["f_px"] * c["baseline_m"])),
                    color=line[0].get_color(), linewidth=1.2,
                    label=f"{n} fit: s - 1 = {fit['depth_scale_error_pct']:+.2f} %, yaw error {fit['yaw_error_deg']:+.4f} deg")
    ax.axhline(1, color="k", linewidth=0.5)
    first = next(iter(lidar.values()))["fit"]
    for edge in (first["range_min_m"], first["range_max_m"]):
        ax.axvline(edge, color="grey", linewidth=0.5, linestyle=":")
    ax.set_xlabel("LiDAR depth [m]")
    ax.set_ylabel("Z_lidar / Z_stereo (bin median)")
    ax.set_title("Depth ratio against range (fit range dotted)", fontsize=10)
    ax.legend(fontsize=8)
    rows = []
    for n, lid in lidar.items():
        d, fit = lid.get("disparity") or {}, lid["fit"]
        rows.append(f"<tr><td>{html.escape(n)}</td><td>{lid['frames']}</td><td>{lid['points']}</td>"
                    + "".join(f"<td>{fmt(d.get(k), u, 2)}</td>" for k, u in (
                        ("d1_pct", " %"), ("bad1_pct", " %"), ("bad2_pct", " %"), ("bad3_pct", " %"),
                        ("avgerr_px", " px"), ("density_pct", " %")))
                    + f"<td>{fmt(fit.get('depth_scale_error_pct'), ' %', 3)}</td><td>{fmt(fit.get('delta_px'), ' px', 3)}</td>"
                    f"<td>{fmt(fit.get('yaw_error_deg'), ' deg', 4)}</td>"
                    f"<td>{html.escape(fit.get('diagnosis') or fit.get('note', ''))}</td></tr>")
    return ("<h2>Depth against LiDAR</h2><p>Each LiDAR point of the stored left image mapped into the "
            "calibration's rectified left image; ground-truth disparity f B / Z of that rectification. D1: "
            "|d - d_gt| &gt; 3 px and &gt; 5 %; bad-N: &gt; N px; invalid estimates count as bad; avgerr over "
            "points with an estimate. The fit Z_lidar / Z_stereo = s (1 + delta g / d) over the bins' medians "
            "(g = 1 + ((u - cx) / f)^2, a turn's larger effect off-centre): s - 1 is a focal-length or baseline "
            "scale error, delta a disparity offset at the image centre, i.e. a yaw error of -delta / f "
            "(docs/evaluation-notes.md).</p>" + fig_to_img(fig, "depth ratio against range")
            + "<table><tr><th>calibration</th><th>frames</th><th>points</th><th>D1</th><th>bad-1</th><th>bad-2</th>"
            "<th>bad-3</th><th>avgerr</th><th>density</th><th>s - 1</th><th>delta</th><th>yaw error</th>"
            "<th>diagnosis</th></tr>" + "".join(rows) + "</table>")


EPOCHS_PREFIX = ["epoch", "pair", "t_ns", "observations"]  # docs/formats.md "epochs.csv"
ANGLES = ("roll", "pitch", "yaw")


def epochs_series(header, rows):
    """epochs.csv columns: time since the first epoch (s), observations, {parameter: (values,
    sigmas or None)} of the parameters that move (the held ones are constant)."""
    t = (numeric(rows, 2) - numeric(rows, 2)[0]) * 1e-9
    series = {}
    for k, name in enumerate(header):
        if k < len(EPOCHS_PREFIX) or name.startswith("sigma."):
            continue
        y = numeric(rows, k)
        sig = numeric(rows, header.index("sigma." + name)) if "sigma." + name in header else None
        if np.isfinite(y).any() and np.nanmax(y) > np.nanmin(y):
            series[name] = (y, sig)
    return t, numeric(rows, 3), series


def convergence_figure(n, t, observations, series):
    """One panel per moving parameter, in its own unit (angles in degrees), with its 1-sigma band
    when the file has it; the last panel the observations per epoch."""
    names = list(series)[:11]
    cols = 3
    nrows = (len(names) + 1 + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(11, 2.2 * nrows), squeeze=False)
    flat = axes.ravel()
    for ax, name in zip(flat, names):
        y, sig = series[name]
        scale, unit = (180 / np.pi, " (deg)") if name in ANGLES else (1, "")
        ax.plot(t, y * scale, color="tab:blue", linewidth=1)
        if sig is not None:
            ax.fill_between(t, (y - sig) * scale, (y + sig) * scale, color="tab:blue", alpha=0.2,
                            label="1-sigma")
        ax.set_title(name + unit, fontsize=8)
        ax.tick_params(labelsize=7)
    flat[len(names)].plot(t, observations, color="tab:grey", linewidth=1)
    flat[len(names)].set_title("observations per epoch (SRE: triplets so far)", fontsize=8)
    for ax in flat[len(names) + 1:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("time since the first epoch (s)", fontsize=7)
    fig.suptitle(f"{n}: self-calibration per epoch (incremental mode)", fontsize=10)
    fig.tight_layout()
    return fig_to_img(fig, f"convergence {n}")


def section_convergence(eval_dir, names):
    cells = []
    for n in names:
        path = os.path.join(eval_dir, f"epochs_{n}.csv")
        if not os.path.exists(path):
            continue
        header, rows = read_csv(path)
        if header[:len(EPOCHS_PREFIX)] != EPOCHS_PREFIX:
            cells.append(f"<p>{html.escape(n)}: epochs.csv has an older layout ({html.escape(','.join(header[:3]))}"
                         ", ...), not plotted; docs/formats.md gives the current one.</p>")
            continue
        if rows:
            cells.append(convergence_figure(n, *epochs_series(header, rows)))
    if not cells:
        return "<h2>Self-calibration convergence</h2><p>No epochs.csv (batch mode or no self-calibration).</p>"
    return ("<h2>Self-calibration convergence</h2><p>The incremental mode's estimate after each "
            "epoch (CALDIR epochs.csv), one panel per parameter that moved, in its own unit; the "
            "band is the 1-sigma where the method tracks it per epoch (epipolar).</p>" + "".join(cells))


def section_timings(summary, names):
    t = summary["timings"]
    rows = []
    for n in names:
        v = t.get(n)
        if isinstance(v, dict):
            rows.append(f"<tr><td>{html.escape(n)}</td>" + "".join(
                f"<td>{fmt(v.get(k), ' s', 1)}</td>" for k in
                ("rectification_quality_s", "sgbm_s", "ground_truth_s", "depth_s", "total_s")) + "</tr>")
    # The calibrations' own timings (calibration.json timings_s): one column per stage, total last.
    cals = summary["calibrations"]
    stages = sorted({k for n in names for k in cals[n].get("calibration_timings", {})},
                    key=lambda k: (k == "total", k))
    calt = []
    for n in names:
        ct = cals[n].get("calibration_timings")
        if ct:
            calt.append(f"<tr><td>{html.escape(n)}</td>" + "".join(
                f"<td>{fmt(ct.get(k), ' s', 2) if k in ct else '-'}</td>" for k in stages) + "</tr>")
    caltable = ("<h3>Calibration timings</h3><p>Each calibration's own timings (calibration.json "
                "timings_s) per stage.</p><table><tr><th>calibration</th>" +
                "".join(f"<th>{html.escape(k)}</th>" for k in stages) + "</tr>" + "".join(calt) +
                "</table>") if calt else ""
    return ("<h2>Timings</h2><table><tr><th>calibration</th><th>rectification + matching</th><th>SGBM</th>"
            "<th>ground truth</th><th>depth vs GNSS</th><th>total</th></tr>" + "".join(rows) +
            f"</table><p>eval total {fmt(t.get('total_s'), ' s', 1)}.</p>" + caltable)


def load_json_or_exit_code(path, exit_code, what=""):
    """(the parsed file, 0), or (None, exit_code) after naming the file and the problem on stderr.
    report_inputs.read_json raises with other wording; this keeps make_report's messages."""
    try:
        with open(path) as f:
            return json.load(f), 0
    except (OSError, ValueError) as e:
        print(f"make_report: {path}: {what}{e}", file=sys.stderr)
        return None, exit_code


def read_summary(spath, schema_path):
    """summary.json, validated against the schema; (summary, None) or (None, exit code)."""
    if not os.path.exists(spath):
        print(f"make_report: {spath}: missing", file=sys.stderr)
        return None, 2
    summary, rc = load_json_or_exit_code(spath, 2)
    if rc:
        return None, rc
    try:
        import jsonschema
    except ImportError:
        print("make_report: python3-jsonschema is missing (run tools/setup.sh)", file=sys.stderr)
        return None, 1
    schema, rc = load_json_or_exit_code(schema_path, 1, "cannot read the schema: ")
    if rc:
        return None, rc
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(summary),
                    key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        where = "/".join(str(p) for p in errors[0].absolute_path) or "(top)"
        print(f"make_report: {spath}: at {where}: {errors[0].message} "
              f"({len(errors)} error(s) against {schema_path})", file=sys.stderr)
        return None, 2
    return summary, 0


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--eval", required=True, dest="eval_dir")
    ap.add_argument("--out", required=True)
    ap.add_argument("--schema", default=SCHEMA, help="summary.json's JSON Schema")
    a = ap.parse_args()
    summary, rc = read_summary(os.path.join(a.eval_dir, "summary.json"), a.schema)
    if summary is None:
        return rc
    names = cal_names(summary)
    sw = summary["software"]
    parts = [
        f"<h1>stereocal evaluation: {html.escape(str(summary.get('session')))}</h1>",
        f"<p>stereocal {html.escape(str(sw.get('version')))} ({html.escape(str(sw.get('git')))}); "
        f"{summary.get('frames_selected')} of {summary.get('frames_total')} stereo pairs evaluated; "
        f"image {summary.get('image_size')}; overall: <b class='{'pass' if summary.get('pass') else 'fail'}'>"
        f"{'pass' if summary.get('pass') else 'FAIL'}</b></p>",
        reference_verdict(summary),
        section_summary(summary, names),
        section_selfcal(summary, names),
        section_health(summary),
        section_parameters(a.eval_dir, names),
        section_projection_diff(a.eval_dir, names, summary),
        section_rectification(a.eval_dir, names, summary),
        section_disparity(a.eval_dir, names, summary),
        section_depth(a.eval_dir, names, summary),
        section_depth_lidar(names, summary),
        section_convergence(a.eval_dir, names),
        section_timings(summary, names),
    ]
    write_atomic(a.out, page("stereocal report", parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
