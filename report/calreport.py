"""Analysis behind the reference-calibration report (make_calreport.py, docs/reference-calibration.md):
residuals, board coverage, projection uncertainty, stereo geometry with 1-sigma, and the verdict.

Everything mrcal can compute is computed by mrcal (python3-mrcal) from the models'
optimization_inputs: the board corners the solve predicts (hypothesis_board_corner_positions),
projection_uncertainty, the valid-intrinsics region, projection_diff. A model without
optimization_inputs (the OpenCV backend) gets what calibration.json offers instead: its per-view
RMS, its outlier count and its covariance (intrinsics + right_from_left), and the report says so.
"""
import math
import os

import numpy as np

import mrcal
from report_inputs import InputError, read_json, read_yaml
from rig_geometry import roll_pitch_yaw_deg

SIDES = ("left", "right")
ROW_NAMES = ("top", "middle", "bottom")
COL_NAMES = ("left", "centre", "right")
# Distances of the uncertainty maps; None is infinity (mrcal's atinfinity).
MAP_DISTANCES_M = (10.0, 50.0, None)
THRESHOLD_KEYS = {
    "format": str, "max_rms_px": float, "max_outlier_fraction": float,
    "outlier_view_rms_factor": float, "coverage_grid": list, "min_region_coverage": float,
    "uncertainty_distance_m": (float, type(None)), "max_uncertainty_px": float,
    "min_valid_region_fraction": float, "max_rotation_sigma_deg": float,
    "max_baseline_sigma_mm": float, "max_compare_median_px": float,
}
THRESHOLDS_FORMAT = "stereocal-calreport-thresholds/1"
DEFAULT_THRESHOLDS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "calreport_thresholds.yaml")


def distance_label(d):
    return "infinity" if d is None else f"{d:g} m"


def distance_key(d):
    """A map distance as a JSON key: at_10_m, at_50_m, at_infinity."""
    return "at_infinity" if d is None else f"at_{d:g}_m"


def region_name(row, col):
    """'top-left', 'top', 'centre', ... for a cell of the 3 x 3 split of an imager."""
    r, c = ROW_NAMES[row], COL_NAMES[col]
    if r == "middle":
        return c
    return r if c == "centre" else f"{r}-{c}"


def region_phrase(region):
    """How the verdict names a region: 'top-left', 'left edge', 'centre'."""
    return region if "-" in region or region == "centre" else f"{region} edge"


def region_of(u, v, width, height):
    """(row, col) of the 3 x 3 region holding pixel (u, v)."""
    return min(int(3 * v / height), 2), min(int(3 * u / width), 2)


# ---------------------------------------------------------------- inputs


def typed(path, key, value, kind):
    """value checked against kind: float (a finite number), (float, None), str or list."""
    if value is None and kind == (float, type(None)):
        return None
    if kind in (float, (float, type(None))):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{path}: {key}: {value!r} is not a finite number")
        return float(value)
    if not isinstance(value, kind):
        raise InputError(f"{path}: {key}: {value!r} is not a {kind.__name__}")
    return value


def load_thresholds(path):
    """The verdict's thresholds (report/calreport_thresholds.yaml documents each key); every key
    is required, unknown keys are refused."""
    doc = read_yaml(path, "thresholds")
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a map of thresholds")
    for k in doc:
        if k not in THRESHOLD_KEYS:
            raise InputError(f"{path}: {k}: unknown key (allowed: {', '.join(THRESHOLD_KEYS)})")
    th = {}
    for k, kind in THRESHOLD_KEYS.items():
        if k not in doc:
            raise InputError(f"{path}: {k}: missing")
        th[k] = typed(path, k, doc[k], kind)
    if th["format"] != THRESHOLDS_FORMAT:
        raise InputError(f"{path}: format: {th['format']!r}, expected {THRESHOLDS_FORMAT!r}")
    g = th["coverage_grid"]
    if len(g) != 2 or not all(isinstance(n, int) and n >= 3 for n in g):
        raise InputError(f"{path}: coverage_grid: expected [columns, rows], integers >= 3")
    if th["uncertainty_distance_m"] not in MAP_DISTANCES_M:
        raise InputError(f"{path}: uncertainty_distance_m: one of 10, 50 or null (infinity)")
    return th


def read_corners_vnl(path):
    """mrcal's corners cache: {filename: (N, 2) corners, NaN where a corner is missing}, None for
    an image without a board."""
    out = {}
    try:
        lines = open(path).read().splitlines()
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from e
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        f = line.split()
        if len(f) != 4:
            raise InputError(f"{path}:{n}: expected 'filename x y level'")
        if f[1] == "-":
            out.setdefault(f[0], None)
            continue
        try:
            xy = (float(f[1]), float(f[2])) if f[3] != "-" else (math.nan, math.nan)
        except ValueError:
            raise InputError(f"{path}:{n}: x y are not numbers") from None
        if not all(math.isfinite(c) for c in xy) and f[3] != "-":
            raise InputError(f"{path}:{n}: non-finite corner")
        out.setdefault(f[0], [])
        out[f[0]].append(xy)
    return {k: (None if v is None else np.array(v, dtype=float)) for k, v in out.items()}


def read_model(path):
    try:
        return mrcal.cameramodel(path)
    except Exception as e:  # mrcal raises plain Exceptions on parse errors
        raise InputError(f"{path}: not a readable mrcal cameramodel: {e}") from e


def read_caldir(caldir):
    """The models, calibration.json and corners.vnl of a reference CALDIR."""
    if not os.path.isdir(caldir):
        raise InputError(f"{caldir}: not a folder")
    for f in ("left.cameramodel", "calibration.json", "corners.vnl"):
        if not os.path.exists(os.path.join(caldir, f)):
            raise InputError(f"{os.path.join(caldir, f)}: missing (a CALDIR of stereocal calibrate has it)")
    models = {"left": read_model(os.path.join(caldir, "left.cameramodel"))}
    if os.path.exists(os.path.join(caldir, "right.cameramodel")):
        models["right"] = read_model(os.path.join(caldir, "right.cameramodel"))
    return models, read_json(os.path.join(caldir, "calibration.json"), "calibration.json"), read_corners_vnl(
        os.path.join(caldir, "corners.vnl"))


# ---------------------------------------------------------------- per-camera observations


def match_files(obs_xy, vnl):
    """The corners.vnl image of each observation: the one whose corners are the observed ones
    (the solve's order of observations is not stored, its coordinates are)."""
    keys = [(f, c) for f, c in vnl.items() if c is not None]
    out = []
    for xy in obs_xy:
        flat = xy.reshape(-1, 2)
        best, err = None, math.inf
        for f, c in keys:
            if c.shape != flat.shape:
                continue
            d = np.nanmax(np.abs(c - flat)) if np.isfinite(c).any() else math.inf
            if d < err:
                best, err = f, d
        out.append(best if err < 1e-3 else "(not in corners.vnl)")
    return out


def board_geometry(pcam):
    """Distance (m) and tilt (deg, board normal against the line of sight) of one view's corners
    in camera coordinates, shape (H, W, 3)."""
    p = pcam.reshape(-1, 3)
    centre = p.mean(axis=0)
    normal = np.linalg.svd(p - centre)[2][2]
    d = float(np.linalg.norm(centre))
    tilt = math.degrees(math.acos(min(1.0, abs(float(normal @ centre)) / d)))
    return d, tilt


def camera_from_optimization_inputs(model, vnl):
    """Residual vectors of every corner the solve saw (inliers and the outliers it removed), the
    views' image files, distances and tilts, from mrcal's own board model of the solve."""
    oi = model.optimization_inputs()
    icam = model.icam_intrinsics()
    obs = oi["observations_board"]
    sel = oi["indices_frame_camintrinsics_camextrinsics"][:, 1] == icam
    pcam = mrcal.hypothesis_board_corner_positions(**oi)[0][sel]
    q_solve = mrcal.project(pcam, oi["lensmodel"], oi["intrinsics"][icam])
    o = obs[sel]
    files = match_files(o[..., :2], vnl)
    # A corner corners.vnl has but the solve weights <= 0 is one the solve removed.
    detected = np.array([np.isfinite(vnl[f]).all(axis=1) if f in vnl else view[..., 2].ravel() > 0
                         for f, view in zip(files, o)]).reshape(o.shape[:3])
    geometry = [board_geometry(p) for p in pcam]
    return {
        "q": o[..., :2].reshape(len(o), -1, 2),
        "residual": (q_solve - o[..., :2]).reshape(len(o), -1, 2),
        "inlier": (o[..., 2] > 0).reshape(len(o), -1),
        "removed": ((o[..., 2] <= 0) & detected).reshape(len(o), -1),
        "files": files,
        "board_width": o.shape[2],
        "distance_m": np.array([g[0] for g in geometry]),
        "tilt_deg": np.array([g[1] for g in geometry]),
    }


def camera_from_calibration_json(side, info, vnl):
    """What calibration.json offers without optimization_inputs: per-view RMS and outlier counts;
    the corners themselves from corners.vnl (no residual vectors)."""
    cam = 0 if side == "left" else 1
    views = [v for v in info.get("per_view", []) if v.get("camera") == cam]
    files = [v["path"] for v in views]
    q = [vnl[f] for f in files if vnl.get(f) is not None]
    return {
        # Views may hold different corner counts (AprilTag grids): all corners as one "view".
        "q": np.concatenate(q)[None] if q else np.zeros((1, 0, 2)),
        "residual": None,
        "view_rms_px": np.array([v["rms_px"] for v in views], dtype=float),
        "view_points": np.array([v["points"] for v in views], dtype=int),
        "view_outliers": np.array([v["outliers"] for v in views], dtype=int),
        "files": files,
    }


def removed_corners(cam, view):
    """[row, column] on the board of each corner the solve removed from a view ([] without
    optimization_inputs: calibration.json has counts only)."""
    if cam["residual"] is None:
        return []
    return [[int(k) // cam["board_width"], int(k) % cam["board_width"]] for k in np.flatnonzero(cam["removed"][view])]


def residual_summary(cam, th):
    """RMS, percentiles and per-view RMS of one camera; the views beyond
    outlier_view_rms_factor x the camera's RMS are named."""
    if cam["residual"] is not None:
        e = np.linalg.norm(cam["residual"], axis=-1)
        inl = cam["inlier"]
        with np.errstate(invalid="ignore"):
            view_rms = np.sqrt(np.nanmean(np.where(inl, e * e, np.nan), axis=1))
        points, outliers = int(inl.sum()), int(cam["removed"].sum())
        rms = float(np.sqrt(np.mean(e[inl] ** 2))) if points else math.nan
        p95 = float(np.percentile(e[inl], 95)) if points else math.nan
        view_outliers = cam["removed"].sum(axis=1)
    else:
        view_rms, view_outliers = cam["view_rms_px"], cam["view_outliers"]
        points = int(cam["view_points"].sum())
        outliers = int(view_outliers.sum())
        rms = float(np.sqrt(np.sum(view_rms ** 2 * cam["view_points"]) / points)) if points else math.nan
        p95 = None
    order = np.argsort(-np.nan_to_num(view_rms, nan=-1))
    limit = th["outlier_view_rms_factor"] * rms
    views = [{"file": cam["files"][i], "rms_px": float(view_rms[i]), "removed_corners": int(view_outliers[i]),
              "removed": removed_corners(cam, i), "outlier_view": bool(view_rms[i] > limit)} for i in order]
    return {"rms_px": rms, "p95_px": p95, "points": points, "outliers": outliers,
            "outlier_fraction": outliers / max(points + outliers, 1),
            "views": len(views), "outlier_view_limit_px": float(limit), "worst_views": views[:8],
            "outlier_views": [v["file"] for v in views if v["outlier_view"]]}


def coverage(cam, width, height, grid):
    """Corners per cell of a grid over the imager, and per 3 x 3 region the fraction of its cells
    (by cell centre) that hold at least one corner."""
    gw, gh = grid
    q = cam["q"].reshape(-1, 2)
    if cam["residual"] is not None:
        q = q[cam["inlier"].reshape(-1)]
    q = q[np.isfinite(q).all(axis=1)]
    counts, _, _ = np.histogram2d(q[:, 1], q[:, 0], bins=[gh, gw], range=[[0, height], [0, width]])
    regions = {}
    for r in range(3):
        for c in range(3):
            cells = [counts[j, i] for j in range(gh) for i in range(gw)
                     if region_of((i + 0.5) * width / gw, (j + 0.5) * height / gh, width, height) == (r, c)]
            regions[region_name(r, c)] = float(np.mean(np.array(cells) > 0)) if cells else 0.0
    return counts, regions


# ---------------------------------------------------------------- uncertainty


def imager_grid(model, gw=24):
    w, h = model.imagersize()
    gh = max(2, round(gw * h / w))
    u, v = np.linspace(0, w - 1, gw), np.linspace(0, h - 1, gh)
    return np.stack(np.meshgrid(u, v), axis=-1)


def uncertainty_mrcal(model, q):
    """mrcal.projection_uncertainty (worst-direction 1-sigma, px) at each pixel q per distance; the
    finite distances in one call (each call propagates the whole solve's covariance)."""
    lens, intr = model.intrinsics()
    vdir = mrcal.unproject(q, lens, intr, normalize=True)
    finite = [d for d in MAP_DISTANCES_M if d is not None]
    s = mrcal.projection_uncertainty(np.stack([vdir * d for d in finite]), model=model, atinfinity=False,
                                     what="worstdirection-stdev")
    out = {distance_key(d): s[i] for i, d in enumerate(finite)}
    out[distance_key(None)] = mrcal.projection_uncertainty(vdir, model=model, atinfinity=True,
                                                           what="worstdirection-stdev")
    return {distance_key(d): out[distance_key(d)] for d in MAP_DISTANCES_M}


def covariance_block(info, names):
    st = info.get("state") or {}
    all_names = st.get("names") or []
    cov = st.get("covariance")
    if cov is None or not all(n in all_names for n in names):
        return None
    c = np.array(cov, dtype=float)
    c = c.reshape(len(all_names), len(all_names))
    idx = [all_names.index(n) for n in names]
    return c[np.ix_(idx, idx)]


def uncertainty_from_covariance(side, model, info, q):
    """Without optimization_inputs: the worst-direction 1-sigma of q from calibration.json's
    covariance of this camera's intrinsics (and right_from_left for the right camera), through
    mrcal.project's gradients. The board poses are marginalised out, so a shift of the principal
    point that a rotation of all board poses would absorb counts in full: this overstates the
    uncertainty, most in the corners (mrcal's projection_uncertainty compensates for the
    reference frame). The report shows it and the verdict does not judge it."""
    lens, intr = model.intrinsics()
    names = [f"{side}.{n}" for n in intrinsic_names(info, side)]
    ext = [f"right_from_left.{n}" for n in ("rx", "ry", "rz", "tx", "ty", "tz")] if side == "right" else []
    cov = covariance_block(info, names + ext)
    if cov is None:
        return None
    vdir = mrcal.unproject(q, lens, intr, normalize=True)
    rt = model.extrinsics_rt_fromref()
    out = {}
    for d in MAP_DISTANCES_M:
        p_left = vdir * (1e6 if d is None else d)  # infinity: far enough that t no longer matters
        # The grid is the right camera's pixels; its points in left coordinates, so that the
        # right_from_left derivative applies.
        p_ref = mrcal.transform_point_rt(mrcal.invert_rt(rt), p_left)
        p_cam, dp_drt, _ = mrcal.transform_point_rt(rt, p_ref, get_gradients=True)
        _, dq_dp, dq_di = mrcal.project(p_cam, lens, intr, get_gradients=True)
        J = np.concatenate([dq_di] + ([dq_dp @ dp_drt] if ext else []), axis=-1)
        var = J @ cov @ np.swapaxes(J, -1, -2)
        out[distance_key(d)] = np.sqrt(np.linalg.eigvalsh(var)[..., -1])
    return out


def intrinsic_names(info, side):
    cam = info.get(side) or {}
    return cam.get("intrinsic_names") or []


def valid_region(model):
    """mrcal's valid-intrinsics region: the model's own, else computed as mrcal-calibrate-cameras
    does (its default parameters: uncertainty 1 px, mean 0.5, stdev 1.5, count 3, at infinity)."""
    r = model.valid_intrinsics_region()
    if r is not None or model.optimization_inputs() is None:
        return r, "the model's"
    try:
        from mrcal.calibration import _compute_valid_intrinsics_region
        return _compute_valid_intrinsics_region(model, 1.0, 0.5, 1.5, 3, 0), \
            "computed as mrcal-calibrate-cameras does"
    except Exception as e:  # a private mrcal function: tolerate its absence in other versions
        return None, f"not available ({e})"


def valid_region_fraction(model, region, q):
    """The share of the grid q inside the region (mrcal.is_within_valid_intrinsics_region); an
    empty region (no pixel passes mrcal's thresholds) is 0."""
    if len(region) < 3:
        return 0.0
    return float(np.mean(mrcal.is_within_valid_intrinsics_region(q.reshape(-1, 2), model)))


def region_max(values, q, width, height):
    out = {}
    for r in range(3):
        for c in range(3):
            m = np.array([[region_of(u, v, width, height) == (r, c) for u, v in row] for row in q])
            out[region_name(r, c)] = float(np.nanmax(values[m])) if m.any() else math.nan
    return out


# ---------------------------------------------------------------- stereo


def stereo_geometry(models, info):
    """roll / pitch / yaw (docs/conventions.md) and the baseline of right_from_left with their
    1-sigma from calibration.json's covariance (first-order, numerical derivatives)."""
    rt = mrcal.compose_rt(models["right"].extrinsics_rt_fromref(),
                          mrcal.invert_rt(models["left"].extrinsics_rt_fromref()))
    cov = covariance_block(info, [f"right_from_left.{n}" for n in ("rx", "ry", "rz", "tx", "ty", "tz")])

    def figures(x):
        a = roll_pitch_yaw_deg(x)
        return np.array([a["roll_deg"], a["pitch_deg"], a["yaw_deg"], np.linalg.norm(x[3:])])

    f0 = figures(rt)
    sig = [None] * 4
    if cov is not None:
        J = np.zeros((4, 6))
        for i in range(6):
            h = np.zeros(6)
            h[i] = 1e-7
            J[:, i] = (figures(rt + h) - figures(rt - h)) / 2e-7
        sig = list(np.sqrt(np.diag(J @ cov @ J.T)))
    keys = ("roll_deg", "pitch_deg", "yaw_deg", "baseline_m")
    out = {k: float(v) for k, v in zip(keys, f0)}
    out.update({k.replace("_deg", "_sigma_deg").replace("_m", "_sigma_m"): (None if s is None else float(s))
                for k, s in zip(keys, sig)})
    out["translation_m"] = [float(t) for t in rt[3:]]
    out["sigma_source"] = "calibration.json state.covariance" if cov is not None else "none"
    return out


def compare_models(models, earlier_dir):
    """mrcal.projection_diff of each camera against an earlier reference (implied rotation fitted
    mrcal's default way, no uncertainties)."""
    out = {}
    for side, m in models.items():
        path = os.path.join(earlier_dir, f"{side}.cameramodel")
        if not os.path.exists(path):
            raise InputError(f"{path}: missing (--compare needs the same cameras)")
        other = read_model(path)
        if tuple(other.imagersize()) != tuple(m.imagersize()):
            raise InputError(f"{path}: imager {other.imagersize()} differs from {m.imagersize()}")
        diff, _, q0, _ = mrcal.projection_diff((other, m), gridn_width=40, use_uncertainties=False)
        out[side] = {"grid": diff, "q": q0, "median_px": float(np.nanmedian(diff)),
                     "p95_px": float(np.nanpercentile(diff, 95))}
    return out


# ---------------------------------------------------------------- verdict


def check(reasons, ok, what, camera, message, advice, region=None):
    if not ok:
        reasons.append({"check": what, "camera": camera, "region": region, "message": message,
                        "advice": advice})


def camera_checks(side, c, th, reasons):
    """RMS, removed corners, per-region coverage and uncertainty of one camera."""
    r = c["residuals"]
    check(reasons, not (r["rms_px"] > th["max_rms_px"]), "rms", side,
          f"RMS reprojection error of the {side} camera {r['rms_px']:.3f} px (limit {th['max_rms_px']} px)",
          "look at the views named under the residuals: blur, a wrong board size, or corners detected on the wrong"
          " square; remove or retake them")
    check(reasons, r["outlier_fraction"] <= th["max_outlier_fraction"], "outliers", side,
          f"the solve removed {r['outliers']} corners of the {side} camera ({100 * r['outlier_fraction']:.1f} %, "
          f"limit {100 * th['max_outlier_fraction']:.1f} %)",
          "the removed corners are listed per view: retake the views that hold most of them")
    dist = distance_label(th["uncertainty_distance_m"])
    # Without optimization_inputs the uncertainty is calibration.json's covariance of the
    # intrinsics alone, which overstates it (see uncertainty_from_covariance): shown, not judged.
    unc = (c.get("uncertainty_region_max_px") or {}) if c["source"] == "optimization_inputs" else {}
    for region, frac in c["coverage"]["regions"].items():
        u = unc.get(region)
        there = f": projection uncertainty {u:.2f} px at {dist} there" if u is not None and math.isfinite(u) else ""
        where = region_phrase(region)
        check(reasons, frac >= th["min_region_coverage"], "coverage", side,
              f"the {where} of the {side} imager is not covered ({100 * frac:.0f} % of its cells hold a "
              f"corner, at least {100 * th['min_region_coverage']:.0f} % needed){there}",
              f"take views with the board {'in' if where != region + ' edge' else 'along'} the {where}"
              f"{' corner' if '-' in region else ''} of the {side} image", region)
    uncovered = {r for r, frac in c["coverage"]["regions"].items() if frac < th["min_region_coverage"]}
    # An uncovered region's message already names its uncertainty; the uncertainty check speaks
    # for the covered regions, where more of the same views would not be the answer.
    for region, u in unc.items():
        if region in uncovered:
            continue
        check(reasons, not (u > th["max_uncertainty_px"]), "uncertainty", side,
              f"projection uncertainty {u:.2f} px at {dist} in the {region_phrase(region)} of the {side} imager "
              f"(limit {th['max_uncertainty_px']} px)",
              f"the {region_phrase(region)} is covered but weakly constrained: add views with the board there nearer to the"
              " cameras and tilted by 30-45 degrees", region)
    vf = c.get("valid_region_fraction")
    check(reasons, vf is None or vf >= th["min_valid_region_fraction"], "valid_region", side,
          f"mrcal's valid-intrinsics region covers {100 * (vf or 0):.0f} % of the {side} imager "
          f"(at least {100 * th['min_valid_region_fraction']:.0f} % needed)",
          "cover the imager's edges and corners with the board")


def verdict(report, th):
    """pass, and the failed checks each with a message and advice."""
    reasons = []
    for side, c in report["cameras"].items():
        camera_checks(side, c, th, reasons)
    st = report.get("stereo")
    if st:
        rs = [st.get(k) for k in ("roll_sigma_deg", "pitch_sigma_deg", "yaw_sigma_deg")]
        worst = max((s for s in rs if s is not None), default=None)
        check(reasons, worst is None or worst <= th["max_rotation_sigma_deg"], "rotation_sigma", None,
              f"relative rotation 1-sigma up to {worst or 0:.4f} deg (limit {th['max_rotation_sigma_deg']} deg)",
              "more stereo views where both cameras see the whole board, at several distances")
        bs = st.get("baseline_sigma_m")
        check(reasons, bs is None or bs * 1e3 <= th["max_baseline_sigma_mm"], "baseline_sigma", None,
              f"baseline 1-sigma {1e3 * (bs or 0):.2f} mm (limit {th['max_baseline_sigma_mm']} mm)",
              "more stereo views with the board near the cameras")
    for side, d in (report.get("compare") or {}).get("cameras", {}).items():
        check(reasons, d["median_px"] <= th["max_compare_median_px"], "compare", side,
              f"the {side} camera projects {d['median_px']:.3f} px (median) differently from the earlier "
              f"reference (limit {th['max_compare_median_px']} px)",
              "the lens or the mounting changed, or one of the two calibrations is weak: compare their"
              " coverage and uncertainty")
    warnings = [f"{side}: outlier view {f} (RMS beyond {c['residuals']['outlier_view_limit_px']:.3f} px)"
                for side, c in report["cameras"].items() for f in c["residuals"]["outlier_views"]]
    return {"pass": not reasons, "reasons": reasons, "warnings": warnings}
