#!/usr/bin/python3
"""Self-contained HTML report of a reference calibration (a CALDIR of `stereocal calibrate`) and
its verdict as JSON (docs/reference-calibration.md "The calibration report",
docs/schemas/calibration_report.schema.json).

    make_calreport.py --cal CALDIR --session SESSION --out report.html --json calibration_report.json
                      [--thresholds FILE] [--compare EARLIER_CALDIR]

Runs under Debian's /usr/bin/python3 (numpy, matplotlib, python3-mrcal, python3-yaml). Without
--thresholds the verdict uses report/calreport_thresholds.yaml and never fails the run; with it a
failed verdict is exit 3. Exit codes: 0 ok, 2 input missing or invalid (the file is named),
3 the verdict failed (--thresholds), 1 other failure.
"""
import argparse
import html
import json
import math
import os
import sys

from html_util import fig_to_img, fmt, page, write_atomic  # first: selects matplotlib's Agg backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import calreport as cr  # noqa: E402

FORMAT = "stereocal-calibration-report/1"


def rel(path, session):
    """An image path as the user knows it: relative to the session folder when inside it."""
    s = os.path.abspath(session) + os.sep
    p = os.path.abspath(path)
    return p[len(s):] if p.startswith(s) else path


# ---------------------------------------------------------------- analysis


def analyse_camera(side, model, info, vnl, th, session):
    has_oi = model.optimization_inputs() is not None
    cam = (cr.camera_from_optimization_inputs(model, vnl) if has_oi
           else cr.camera_from_calibration_json(side, info, vnl))
    cam["files"] = [rel(f, session) for f in cam["files"]]
    w, h = model.imagersize()
    counts, regions = cr.coverage(cam, w, h, th["coverage_grid"])
    q = cr.imager_grid(model)
    unc = cr.uncertainty_mrcal(model, q) if has_oi else cr.uncertainty_from_covariance(side, model, info, q)
    region_poly, region_src = cr.valid_region(model)
    out = {
        "source": "optimization_inputs" if has_oi else "calibration.json",
        "imager": [int(w), int(h)],
        "residuals": cr.residual_summary(cam, th),
        "coverage": {"grid": list(th["coverage_grid"]), "cells_covered_fraction": float(np.mean(counts > 0)),
                     "regions": regions},
        "uncertainty_source": ("mrcal.projection_uncertainty" if has_oi else
                               "calibration.json covariance (intrinsics, right_from_left)" if unc else "none"),
        "uncertainty_px": None, "uncertainty_region_max_px": None, "probes": [],
        "valid_region_source": region_src, "valid_region_fraction": None,
    }
    if "distance_m" in cam:
        out["board"] = {"distance_m": [float(cam["distance_m"].min()), float(cam["distance_m"].max())],
                        "tilt_deg": [float(cam["tilt_deg"].min()), float(cam["tilt_deg"].max())]}
    if unc:
        out["uncertainty_px"] = {k: {"median": float(np.nanmedian(v)), "max": float(np.nanmax(v))}
                                 for k, v in unc.items()}
        key = cr.distance_key(th["uncertainty_distance_m"])
        out["uncertainty_region_max_px"] = cr.region_max(unc[key], q, w, h)
        out["probes"] = probes(q, unc)
    if region_poly is not None:
        out["valid_region_fraction"] = cr.valid_region_fraction(model, region_poly, q)
    plots = {"cam": cam, "counts": counts, "q": q, "unc": unc, "region": region_poly}
    return out, plots


def probes(q, unc):
    """The maps' values at the centre and the four corners of the grid (pixels anyone can
    recompute with mrcal.projection_uncertainty)."""
    gh, gw = q.shape[:2]
    out = []
    for j, i in ((gh // 2, gw // 2), (0, 0), (0, gw - 1), (gh - 1, 0), (gh - 1, gw - 1)):
        for k, v in unc.items():
            out.append({"u_px": float(q[j, i, 0]), "v_px": float(q[j, i, 1]), "distance": k,
                        "sigma_px": float(v[j, i])})
    return out


def analyse(a, th):
    models, info, vnl = cr.read_caldir(a.cal)
    report = {"format": FORMAT, "caldir": os.path.abspath(a.cal), "session": os.path.abspath(a.session),
              "backend": info.get("backend"), "lens_model": info.get("lens_model"),
              "thresholds_file": os.path.abspath(a.thresholds or cr.DEFAULT_THRESHOLDS), "cameras": {}}
    plots = {}
    for side, m in models.items():
        report["cameras"][side], plots[side] = analyse_camera(side, m, info, vnl, th, a.session)
    report["stereo"] = cr.stereo_geometry(models, info) if "right" in models else None
    report["compare"] = None
    if a.compare:
        diff = cr.compare_models(models, a.compare)
        report["compare"] = {"caldir": os.path.abspath(a.compare), "method": "mrcal.projection_diff",
                             "cameras": {s: {k: d[k] for k in ("median_px", "p95_px")} for s, d in diff.items()}}
        plots["compare"] = diff
    report["verdict"] = cr.verdict(report, th)
    report["pass"] = report["verdict"]["pass"]
    return report, plots


# ---------------------------------------------------------------- sections


def section_verdict(report):
    v = report["verdict"]
    head = ("<p class='pass'>The calibration passes every check.</p>" if v["pass"] else
            f"<p class='fail'>The calibration fails {len(v['reasons'])} check(s).</p>")
    items = "".join(f"<li><b>{html.escape(r['message'])}</b>: {html.escape(r['advice'])}.</li>"
                    for r in v["reasons"])
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in v["warnings"])
    src = ", ".join(f"{s}: {c['source']}" for s, c in report["cameras"].items())
    head += key_figures(report)
    return (f"<h2 id='verdict'>Verdict</h2>{head}" + (f"<ul>{items}</ul>" if items else "") +
            (f"<p>Views to look at (not a failure):</p><ul>{warn}</ul>" if warn else "") +
            f"<p>Thresholds: {html.escape(report['thresholds_file'])}. Data: {html.escape(src)}.</p>"
            + missing_inputs_note(report))


def key_figures(report):
    """One row per camera: the figures the verdict looks at."""
    rows = []
    for side, c in report["cameras"].items():
        r, u = c["residuals"], c["uncertainty_px"] or {}
        unc = " / ".join(fmt((u.get(k) or {}).get("max"), "", 3) for k in ("at_10_m", "at_50_m", "at_infinity"))
        rows.append(f"<tr><td>{side}</td><td>{fmt(r['rms_px'], ' px', 4)}</td><td>{r['outliers']} "
                    f"({100 * r['outlier_fraction']:.1f} %)</td><td>{r['views']}</td>"
                    f"<td>{100 * c['coverage']['cells_covered_fraction']:.0f} %</td><td>{unc} px</td></tr>")
    st = report.get("stereo")
    stereo = ""
    if st:
        sig = [st.get(k) for k in ("roll_sigma_deg", "pitch_sigma_deg", "yaw_sigma_deg")]
        baseline_sigma_mm = fmt(st['baseline_sigma_m'] and 1e3 * st['baseline_sigma_m'], '', 3)
        stereo = (f"<p>Baseline {1e3 * st['baseline_m']:.2f} &plusmn; {baseline_sigma_mm} mm; "
                  f"rotation 1-sigma (roll / pitch / yaw) {' / '.join(fmt(s, '', 4) for s in sig)} deg.</p>")
    return ("<table><tr><th>camera</th><th>RMS</th><th>corners removed</th><th>views</th><th>cells covered</th>"
            "<th>max uncertainty at 10 m / 50 m / infinity</th></tr>" + "".join(rows) + "</table>" + stereo)


def missing_note(c):
    if c["source"] == "optimization_inputs":
        return ""
    return ("<p class='fail'>No optimization_inputs in this model: per-view RMS and outlier counts from "
            "calibration.json, no residual vectors (see the verdict section).</p>")


def missing_inputs_note(report):
    """Said once, at the top, when a model lacks optimization_inputs."""
    if all(c["source"] == "optimization_inputs" for c in report["cameras"].values()):
        return ""
    return ("<p class='fail'>This model has no optimization_inputs (e.g. the OpenCV backend): no residual "
            "vectors, no board poses and no mrcal uncertainty. Shown instead: calibration.json's per-view RMS "
            "and outlier counts, the corners of corners.vnl, and the projection uncertainty from "
            "calibration.json's covariance (intrinsics and right_from_left, the board poses marginalised). "
            "That covariance counts in full a principal-point shift that a rotation of all board poses would "
            "absorb, so it overstates the uncertainty, most in the corners: it is shown, and the verdict does "
            "not judge it.</p>")


def residual_figures(side, p, c):
    cam = p["cam"]
    w, h = c["imager"]
    cells = []
    if cam["residual"] is not None:
        e = np.linalg.norm(cam["residual"], axis=-1)
        inl, rem = cam["inlier"], cam["removed"]
        fig, ax = plt.subplots(figsize=(5.2, 4.0))
        hi = max(float(np.percentile(e[inl], 99.5)) * 1.5 if inl.any() else 1.0, 1e-3)
        ax.hist(np.clip(e[inl], 0, hi), bins=60, range=(0, hi), label=f"inliers ({inl.sum()})")
        if rem.any():
            ax.hist(np.clip(e[rem], 0, hi), bins=60, range=(0, hi), color="tab:red",
                    label=f"removed by the solve ({rem.sum()}), clipped at {hi:.2f}")
        ax.set_xlabel("|residual| [px]")
        ax.set_ylabel("corners")
        ax.set_title(f"{side}: residual magnitude, RMS {c['residuals']['rms_px']:.3f} px", fontsize=9)
        ax.legend(fontsize=7)
        cells.append(fig_to_img(fig, f"residual histogram {side}"))
        fig, ax = plt.subplots(figsize=(6.0, 5.0))
        q, r = cam["q"][inl], cam["residual"][inl]
        scale = 0.05 * w / max(float(np.percentile(e[inl], 95)), 1e-6) if inl.any() else 1.0
        qv = ax.quiver(q[:, 0], q[:, 1], r[:, 0] * scale, -r[:, 1] * scale, np.linalg.norm(r, axis=1),
                       angles="xy", scale_units="xy", scale=1, cmap="viridis", width=0.002)
        fig.colorbar(qv, ax=ax, label="|residual| [px]")
        if rem.any():
            ax.plot(cam["q"][rem][:, 0], cam["q"][rem][:, 1], "rx", markersize=4, label="removed by the solve")
            ax.legend(fontsize=7)
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        ax.set_aspect("equal")
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        ax.set_title(f"{side}: residual vectors (solve minus observed),\narrows magnified {scale:.0f} times", fontsize=9)
        cells.append(fig_to_img(fig, f"residual vector field {side}"))
    return cells


def corner_list(corners, most=8):
    text = " ".join(f"({r},{c})" for r, c in corners[:most])
    return text + (f" and {len(corners) - most} more" if len(corners) > most else "") or "-"


def section_residuals(report, plots):
    parts = ["<h2 id='residuals'>Residuals</h2><p>Per corner: the solve's projection of the board minus the "
             "detected corner (mrcal.hypothesis_board_corner_positions, then mrcal.project); RMS = "
             "sqrt(mean |e|^2) over the corners the solve kept. A view is named an outlier view when its RMS "
             "exceeds the thresholds' outlier_view_rms_factor times the camera's RMS.</p>"]
    for side, c in report["cameras"].items():
        r = c["residuals"]
        parts.append(f"<h3>{side} camera</h3>" + missing_note(c))
        parts.append(f"<p>RMS {fmt(r['rms_px'], ' px', 4)}, p95 {fmt(r['p95_px'], ' px', 3)}, {r['points']} corners "
                     f"kept, {r['outliers']} removed by the solve ({100 * r['outlier_fraction']:.2f} %), "
                     f"{r['views']} views.</p>")
        parts.append("<div class='row'>" + "".join(residual_figures(side, plots[side], c)) + "</div>")
        rows = "".join(f"<tr><td>{html.escape(v['file'])}</td><td>{fmt(v['rms_px'], ' px', 4)}</td>"
                       f"<td>{v['removed_corners']}</td><td>{corner_list(v['removed'])}</td>"
                       f"<td class='{'fail' if v['outlier_view'] else 'pass'}'>"
                       f"{'outlier view' if v['outlier_view'] else '-'}</td></tr>" for v in r["worst_views"])
        parts.append(f"<table><tr><th>view (worst first)</th><th>RMS</th><th>corners removed</th>"
                     f"<th>removed (board row, column)</th><th>RMS &gt; {r['outlier_view_limit_px']:.3f} px</th></tr>{rows}</table>")
    return "".join(parts)


def section_coverage(report, plots):
    cells, rows = [], []
    for side, c in report["cameras"].items():
        p = plots[side]
        w, h = c["imager"]
        fig, ax = plt.subplots(figsize=(5.6, 4.6))
        cmap = plt.get_cmap("viridis").copy()
        cmap.set_bad("#400")
        im = ax.imshow(np.ma.masked_equal(p["counts"], 0), extent=[0, w, h, 0], cmap=cmap, aspect="equal")
        ax.set_facecolor("#400")
        fig.colorbar(im, ax=ax, label="corners per cell (dark red: none)")
        for k in (1, 2):
            ax.axvline(k * w / 3, color="w", linewidth=0.8)
            ax.axhline(k * h / 3, color="w", linewidth=0.8)
        for (rname, frac) in c["coverage"]["regions"].items():
            rr, cc = next((i, j) for i in range(3) for j in range(3) if cr.region_name(i, j) == rname)
            ax.text((cc + 0.5) * w / 3, (rr + 0.5) * h / 3, f"{100 * frac:.0f} %", color="w",
                    ha="center", va="center", fontsize=10, weight="bold")
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        ax.set_title(f"{side}: corners per cell; per region: cells with a corner", fontsize=9)
        cells.append(fig_to_img(fig, f"coverage {side}"))
        b = c.get("board")
        rows.append(f"<tr><td>{side}</td><td>{100 * c['coverage']['cells_covered_fraction']:.0f} %</td>"
                    + (f"<td>{b['distance_m'][0]:.1f} - {b['distance_m'][1]:.1f} m</td>"
                       f"<td>{b['tilt_deg'][0]:.0f} - {b['tilt_deg'][1]:.0f} deg</td>" if b else
                       "<td colspan='2'>no board poses (no optimization_inputs)</td>") + "</tr>")
    dist = [plots[s]["cam"] for s in report["cameras"] if "distance_m" in plots[s]["cam"]]
    if dist:
        fig, ax = plt.subplots(figsize=(5.2, 4.0))
        for side, cam in zip(report["cameras"], dist):
            ax.plot(cam["distance_m"], cam["tilt_deg"], "o", markersize=4, label=side)
        ax.set_xlabel("board distance [m]")
        ax.set_ylabel("board tilt against the line of sight [deg]")
        ax.set_title("board poses of the solve", fontsize=9)
        ax.legend(fontsize=7)
        cells.append(fig_to_img(fig, "board distance and tilt"))
    g = next(iter(report["cameras"].values()))["coverage"]["grid"]
    return (f"<h2 id='coverage'>Board coverage</h2><p>Corners the solve kept, counted on a {g[0]} x {g[1]} grid; "
            "white lines split the imager into the 3 x 3 regions the verdict names.</p><div class='row'>" +
            "".join(cells) + "</div><table><tr><th>camera</th><th>cells with a corner</th><th>board distance</th>"
            "<th>board tilt</th></tr>" + "".join(rows) + "</table>")


def uncertainty_vmax(plots, sides):
    """One colour scale for every camera's maps (98th percentile), so they compare by eye."""
    vals = [v.ravel() for s in sides if plots[s]["unc"] for v in plots[s]["unc"].values()]
    return max(float(np.nanpercentile(np.concatenate(vals), 98)), 1e-3) if vals else 1.0


def uncertainty_figure(side, c, p, vmax):
    w, h = c["imager"]
    q, unc = p["q"], p["unc"]
    fig, axes = plt.subplots(1, len(unc), figsize=(5.0 * len(unc), 4.0))
    for ax, (k, v) in zip(np.atleast_1d(axes), unc.items()):
        im = ax.imshow(v, extent=[q[0, 0, 0], q[0, -1, 0], q[-1, 0, 1], q[0, 0, 1]], cmap="turbo",
                       vmin=0, vmax=vmax, aspect="equal")
        if p["region"] is not None and len(p["region"]) >= 3:
            ax.plot(p["region"][:, 0], p["region"][:, 1], "w-", linewidth=1.2)
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        ax.set_title(f"{side} at {k[3:].replace('_', ' ')}: median {np.nanmedian(v):.3f}, max {np.nanmax(v):.3f} px", fontsize=9)
        ax.set_xlabel("u [px]")
    fig.colorbar(im, ax=list(np.atleast_1d(axes)), label="worst-direction 1-sigma [px]", shrink=0.85)
    return fig_to_img(fig, f"projection uncertainty {side}")


def section_uncertainty(report, plots):
    parts = ["<h2 id='uncertainty'>Projection uncertainty</h2><p>The 1-sigma of the projection of a point at "
             "10 m, 50 m and at infinity (worst direction, px), from the noise of the corners through the solve: "
             "mrcal.projection_uncertainty. White: mrcal's valid-intrinsics region, where the uncertainty at infinity "
             "and the residuals' mean, spread and count per cell pass mrcal-calibrate-cameras' default thresholds; "
             "those scale with the corners' noise, so on low-noise data the region can be empty while the "
             "uncertainty is small. The colour scale is shared by both cameras (0 to the 98th percentile).</p>"]
    for side, c in report["cameras"].items():
        parts.append(f"<h3>{side} camera ({html.escape(c['uncertainty_source'])})</h3>")
        if plots[side]["unc"]:
            parts.append(uncertainty_figure(side, c, plots[side], uncertainty_vmax(plots, report["cameras"])))
        else:
            parts.append("<p class='fail'>No uncertainty: neither optimization_inputs nor a covariance in "
                         "calibration.json.</p>")
        vf = c["valid_region_fraction"]
        parts.append(f"<p>Valid-intrinsics region ({html.escape(c['valid_region_source'])}): "
                     + (f"{100 * vf:.0f} % of the imager" if vf is not None else "none") + ".</p>")
    st = report.get("stereo")
    if st:
        def cell(k, unit, scale=1.0, prec=4):
            s = st.get(k.replace("_deg", "_sigma_deg").replace("_m", "_sigma_m"))
            return (f"<td>{st[k] * scale:.{prec}f} &plusmn; " + (f"{s * scale:.{prec}f}" if s is not None else "?")
                    + f" {unit}</td>")
        parts.append("<h3>Stereo geometry</h3><p>right_from_left as roll / pitch / yaw (docs/conventions.md) and "
                     f"the baseline, 1-sigma from {html.escape(st['sigma_source'])}.</p><table><tr><th>roll</th>"
                     "<th>pitch</th><th>yaw</th><th>baseline</th></tr><tr>" + cell("roll_deg", "deg") +
                     cell("pitch_deg", "deg") + cell("yaw_deg", "deg") + cell("baseline_m", "mm", 1e3, 3) +
                     "</tr></table>")
    return "".join(parts)


def section_compare(report, plots):
    cmp = report.get("compare")
    if not cmp:
        return ("<h2 id='compare'>Change against an earlier reference</h2><p>No earlier reference given "
                "(--compare CALDIR).</p>")
    cells = []
    for side, d in plots["compare"].items():
        fig, ax = plt.subplots(figsize=(5.2, 4.0))
        q = d["q"]
        im = ax.imshow(d["grid"], extent=[q[0, 0, 0], q[0, -1, 0], q[-1, 0, 1], q[0, 0, 1]], cmap="turbo",
                       vmin=0, vmax=max(d["p95_px"], 1e-3), aspect="equal")
        fig.colorbar(im, ax=ax, label="|dq| [px]")
        ax.set_title(f"{side}: median {d['median_px']:.4f} px, p95 {d['p95_px']:.4f} px", fontsize=9)
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        cells.append(fig_to_img(fig, f"projection difference {side}"))
    return ("<h2 id='compare'>Change against an earlier reference</h2><p>mrcal.projection_diff against "
            f"{html.escape(cmp['caldir'])} (implied rotation fitted as mrcal does by default, no uncertainties): "
            "how far a pixel moves from the earlier calibration to this one.</p><div class='row'>"
            + "".join(cells) + "</div>")


def render(report, plots):
    v = report["verdict"]
    verdict = f"<b class='{'pass' if v['pass'] else 'fail'}'>{'pass' if v['pass'] else 'FAIL'}</b>"
    parts = [f"<h1>stereocal reference calibration: {html.escape(os.path.basename(report['caldir']))}</h1>",
             f"<p>CALDIR {html.escape(report['caldir'])}; session {html.escape(report['session'])}; backend "
             f"{html.escape(str(report['backend']))}, {html.escape(str(report['lens_model']))}; verdict {verdict}</p>",
             section_verdict(report), section_residuals(report, plots), section_coverage(report, plots),
             section_uncertainty(report, plots), section_compare(report, plots)]
    return page("stereocal calibration report", parts)


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cal")
    ap.add_argument("--session")
    ap.add_argument("--out", help="report.html to write")
    ap.add_argument("--json", help="calibration_report.json to write")
    ap.add_argument("--thresholds", help="the verdict's thresholds; a failed verdict is then exit 3")
    ap.add_argument("--compare", help="an earlier reference CALDIR")
    ap.add_argument("--check-thresholds", metavar="FILE", help="only check a thresholds file")
    ap.add_argument("--quiet", action="store_true", help="print the verdict's reasons only when they fail the run")
    a = ap.parse_args()
    if not a.check_thresholds:
        for k in ("cal", "session", "out", "json"):
            if not getattr(a, k):
                ap.error(f"--{k} is required")
    return a


def main():
    a = parse_args()
    try:
        th = cr.load_thresholds(a.check_thresholds or a.thresholds or cr.DEFAULT_THRESHOLDS)
        if a.check_thresholds:
            return 0
        if not os.path.isdir(a.session):
            raise cr.InputError(f"{a.session}: session folder missing")
        report, plots = analyse(a, th)
    except cr.InputError as e:
        print(f"make_calreport: {e}", file=sys.stderr)
        return 2
    write_atomic(a.out, render(report, plots))
    write_atomic(a.json, json.dumps(finite_or_null(report), indent=2, allow_nan=False) + "\n")
    gate_fails = bool(a.thresholds) and not report["pass"]
    for r in report["verdict"]["reasons"] if gate_fails or not a.quiet else []:
        print(f"verdict: {r['message']}: {r['advice']}", file=sys.stderr)
    return 3 if gate_fails else 0


def finite_or_null(v):
    """Non-finite numbers as null (the suite's JSON convention)."""
    if isinstance(v, dict):
        return {k: finite_or_null(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [finite_or_null(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


if __name__ == "__main__":
    sys.exit(main())
