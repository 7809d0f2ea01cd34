#!/usr/bin/python3
"""Independent projection difference: mrcal.projection_diff on two .cameramodel files.

    mrcal_projdiff.py A.cameramodel B.cameramodel GRIDN_WIDTH
prints JSON {"median_px", "p95_px", "max_px"} (whole imager as the focus region, no
uncertainties: the same definition as `stereocal compare` without --radius).
"""
import json
import sys

import mrcal
import numpy as np

a, b = mrcal.cameramodel(sys.argv[1]), mrcal.cameramodel(sys.argv[2])
w, h = a.imagersize()
difflen, _, _, _ = mrcal.projection_diff((a, b), gridn_width=int(sys.argv[3]), use_uncertainties=False,
                                         focus_radius=max(w, h) * 100)
d = difflen.ravel()
d = d[np.isfinite(d)]
print(json.dumps({"median_px": float(np.median(d)), "p95_px": float(np.percentile(d, 95)),
                  "max_px": float(np.max(d))}))
