#pragma once
// The local step's rotation fit: the rotation R that maximises tr(R S) for a 3x3 covariance
// S = sum_j w_ij e_ij e'_ij^T, i.e. R = V U^T from S = U Sigma V^T with the sign of U's last column
// flipped when det(V U^T) < 0 (never a reflection).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "arap/mesh.h"

namespace arap {

// The reference: Eigen's JacobiSVD.
Eigen::Matrix3d fit_rotation_svd(const Eigen::Matrix3d& covariance);

// The fast path: rotation extraction (Mueller et al. 2016), warm-started from `warm` (the previous
// iteration's rotation, updated in place), iterated to convergence in double precision, with a check that
// the result is the maximum and not another critical point; JacobiSVD where either fails. Agrees with
// fit_rotation_svd to about 1e-12 wherever the rotation is unique.
Eigen::Matrix3d fit_rotation(const Eigen::Matrix3d& covariance, Eigen::Quaterniond& warm);

// Each vertex's rotation fitted to a pose of `rest` (#V by 3), as the local step fits it for spokes and rims
// with clamped cotangent weights: what turns a file's normals with their vertices when a pose is written.
// A vertex that no triangle uses gets the identity.
std::vector<Eigen::Matrix3d> vertex_rotations(const Mesh& rest, const Positions& pose);

}  // namespace arap
