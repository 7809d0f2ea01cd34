"""HTML helpers shared by the suite's self-contained reports (make_report.py for an evaluation,
make_calreport.py for a reference calibration, make_index.py for the nightly index): figures embedded as PNG data URIs, number
formatting, the common style sheet and the page frame, the atomic write.

Runs under Debian's /usr/bin/python3 with numpy and matplotlib.
"""
import base64
import html
import io
import math
import os

import matplotlib

# Selected at import, so that a script importing html_util first gets Agg for its own pyplot;
# pyplot itself (the slow import) only when a figure is drawn, so make_index.py's record step
# does not pay for it.
matplotlib.use("Agg")

STYLE = ("body{font-family:sans-serif;margin:20px;max-width:1350px} table{border-collapse:collapse;margin:8px 0}"
         "td,th{border:1px solid #bbb;padding:3px 6px;font-size:12px;text-align:right}"
         "th{background:#eee} td:first-child{text-align:left} .fail{color:#c00;font-weight:bold}"
         ".pass{color:#070} .row{display:flex;flex-wrap:wrap;gap:8px} img{max-width:100%}")


def fig_to_img(fig, alt, dpi=90):
    """A matplotlib figure as an <img> with the PNG inline (the report stays one file)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    b64 = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{b64}"/>'


def fmt(v, unit="", prec=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{v:.{prec}f}{unit}"
    return html.escape(str(v))


def page(title, parts, extra_style=""):
    """The whole document: parts are HTML fragments in order."""
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(title)}</title><style>{STYLE}{extra_style}</style></head>"
            f"<body>{''.join(parts)}</body></html>")


def write_atomic(path, text):
    """Write to a temporary sibling, then rename: an interrupted run leaves no half file."""
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
