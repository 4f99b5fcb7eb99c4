#include "intrinsic/collection/lighting_transfer.hpp"

#include <string>

#include "intrinsic/collection/matting_laplacian.hpp"
#include "intrinsic/core/error.hpp"
#include "spd_solve.hpp"
#include "image_system.hpp"

namespace intrinsic::collection {

void TransferOptions::validate() const {
  require(constraint_weight > 0.0, "TransferOptions.constraint_weight must be > 0");
  require(smoothness_weight >= 0.0, "TransferOptions.smoothness_weight must be >= 0");
  require(regularization_weight > 0.0, "TransferOptions.regularization_weight must be > 0");
  require(epsilon >= 0.0, "TransferOptions.epsilon must be >= 0");
  linear_solver.validate();
}

TransferResult transfer_lighting(const PhotoCollection& collection, int source_photo, const ImageF& source_illumination,
                                 int target_photo, const ImageF& target_reflectance, std::span<const int> points,
                                 const TransferOptions& options) {
  options.validate();
  const int photos = static_cast<int>(collection.photos.size());
  require(source_photo >= 0 && source_photo < photos, "transfer_lighting: source_photo out of range");
  require(target_photo >= 0 && target_photo < photos, "transfer_lighting: target_photo out of range");
  const CollectionPhoto& source = collection.photos[source_photo];
  const CollectionPhoto& target = collection.photos[target_photo];
  require(source_illumination.channels() == 3 && source_illumination.same_size(source.radiance),
          "transfer_lighting: source_illumination must be 3-channel at the source photo's size");
  require(target_reflectance.channels() == 3 && target_reflectance.same_size(target.radiance),
          "transfer_lighting: target_reflectance must be 3-channel at the target photo's size");

  // The correspondences: pixels of points both photos see.
  std::vector<std::pair<int, int>> shared;  // (target pixel, source pixel)
  const auto add = [&](int point) {
    require(point >= 0 && static_cast<std::size_t>(point) < collection.points.size(), "transfer_lighting: point out of range");
    int in_source = -1, in_target = -1;
    for (const PointObservation& o : collection.observations[point]) {
      if (o.photo == source_photo) in_source = o.pixel;
      if (o.photo == target_photo) in_target = o.pixel;
    }
    if (in_source >= 0 && in_target >= 0) shared.emplace_back(in_target, in_source);
  };
  if (points.empty())
    for (std::size_t i = 0; i < collection.points.size(); ++i) add(static_cast<int>(i));
  else
    for (const int point : points) add(point);
  if (shared.empty())
    throw InvalidArgument("transfer_lighting: " + source.name + " and " + target.name + " see no common 3D point");

  // One matrix for all channels: w_s M + w_r Id + w_c Σ e_x e_xᵀ over the constrained pixels.
  detail::SparseLower matrix = options.smoothness_weight * matting_laplacian(target.radiance, options.epsilon);
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) matrix.coeffRef(i, i) += options.regularization_weight;
  for (const auto& [pixel, unused] : shared) matrix.coeffRef(pixel, pixel) += options.constraint_weight;
  detail::SpdSolver solver(std::move(matrix), options.linear_solver);

  TransferResult result;
  result.shared_points = shared.size();
  result.illumination = ImageF(target.radiance.width(), target.radiance.height(), 3);
  for (int c = 0; c < 3; ++c) {
    double mean = 0.0;
    for (const auto& [unused, pixel] : shared) mean += source_illumination.data()[static_cast<std::size_t>(pixel) * 3 + c];
    mean /= static_cast<double>(shared.size());
    Eigen::VectorXd rhs = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(target.radiance.pixel_count()),
                                                    options.regularization_weight * mean);
    for (const auto& [to, from] : shared)
      rhs[to] += options.constraint_weight * source_illumination.data()[static_cast<std::size_t>(from) * 3 + c];
    Eigen::VectorXd x = Eigen::VectorXd::Constant(rhs.size(), mean);
    solver.solve(rhs, x);
    detail::set_channel(result.illumination, c, x);
  }
  result.termination = solver.termination();
  result.relit = ImageF(target.radiance.width(), target.radiance.height(), 3);
  for (std::size_t i = 0; i < result.relit.size(); ++i)
    result.relit.data()[i] = target_reflectance.data()[i] * std::max(result.illumination.data()[i], 0.0f);
  return result;
}

}  // namespace intrinsic::collection
