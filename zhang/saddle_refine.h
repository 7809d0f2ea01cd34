// Sub-pixel chessboard corners by fitting a blurred ideal corner to the image intensities.
//
// Model, in a (2h+1)^2 window around each corner c (pixel centres at integers):
//   I(p) = b + a * erf(n1 . (p - c) / s) * erf(n2 . (p - c) / s),   n_i = (cos t_i, sin t_i),
// the two board lines through the corner with unit normals n1, n2, a blur scale s (sqrt(2) times
// a Gaussian sigma), contrast a and offset b: 7 parameters, least squares (ceres::TinySolver).
// The ideal corner is point-symmetric about c and so are the blur and the pixel's area
// integration, so the fitted centre is unbiased also for the oblique (non-orthogonal) corners of
// a tilted board, where the product of two erfs is only an approximation of the blurred pattern.
//
// Why not cv::cornerSubPix alone: it puts the corner where the image gradients in the window are
// orthogonal to (p - c); its error is many times the limit set by the image noise and correlated
// within an image (it follows the board's pose), which biases the stereo rotation. The figures,
// for both, are in docs/reference-calibration.md, "Corner refinement".
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace stereocal::zhang {

struct SaddleRefineStats {
  int refined = 0;  // corners moved to the fitted saddle
  int kept = 0;     // fits rejected (window off the image, no convergence, implausible shape)
};

// corners: a rows x cols grid in row-major order (the detectors' order), refined in place; the
// grid neighbours give the initial line directions. half: window half-size in pixels (the caller
// keeps it below the corner spacing). A corner whose fit fails keeps its input position.
SaddleRefineStats RefineCornersSaddle(const cv::Mat& gray, int rows, int cols, int half,
                                      std::vector<cv::Point2f>* corners);

}  // namespace stereocal::zhang
