#pragma once

#include <Eigen/SparseCore>

#include "intrinsic/core/image.hpp"

namespace intrinsic::collection {

// The matting Laplacian of Levin, Lischinski and Weiss 2008 (eq. 12 there) for 3x3 windows of a
// 3-channel guide image I: for every window w fully inside the image, with mean μ_w and
// covariance Σ_w of I over its 9 pixels,
//   L_ij += δ_ij − (1 + (I_i − μ_w)ᵀ (Σ_w + ε/9 · Id)⁻¹ (I_j − μ_w)) / 9   for i, j in w.
// sᵀ L s equals Σ_w min_{a,b} Σ_{y∈w} (s(y) − aᵀI(y) − b)² + ε|a|², the smoothness prior of
// Laffont et al. 2012, eq. 10-11. Pixel i = x + y·width. Returns the lower triangle
// (column-major), to be used through selfadjointView<Lower>().
Eigen::SparseMatrix<double> matting_laplacian(const ImageF& guide, double epsilon);

}  // namespace intrinsic::collection
