#!/usr/bin/python3
"""Independent projection difference: mrcal.projection_diff on two .cameramodel files.

    mrcal_projdiff.py A.cameramodel B.cameramodel GRIDN_WIDTH [whole]
prints JSON {"median_px", "p95_px", "max_px", "mean_px"}. No uncertainties, so mrcal fits the
implied rotation within its default focus radius min(W, H) / 6 of the imager centre (the
definition of `stereocal compare` without --focus-radius); `whole` fits it over the whole imager
(mrcal's max(W, H) * 100, `stereocal compare --focus-radius 0`).
"""
import json
import sys

import mrcal
import numpy as np

a, b = mrcal.cameramodel(sys.argv[1]), mrcal.cameramodel(sys.argv[2])
w, h = a.imagersize()
kwargs = {"focus_radius": max(w, h) * 100} if sys.argv[4:] == ["whole"] else {}
difflen, _, _, _ = mrcal.projection_diff((a, b), gridn_width=int(sys.argv[3]),
                                         use_uncertainties=False, **kwargs)
d = difflen.ravel()
d = d[np.isfinite(d)]
print(json.dumps({"median_px": float(np.median(d)), "p95_px": float(np.percentile(d, 95)),
                  "max_px": float(np.max(d)), "mean_px": float(np.mean(d))}))
