#pragma once

#include <vector>

#include <Eigen/Core>

#include "intrinsic/synth/lighting.hpp"
#include "intrinsic/synth/scene.hpp"

namespace intrinsic::synth {

// A Lighting turned into its fixed shadow-ray samples (see lighting.hpp), ready to shade many
// points of one scene. Keeps a copy of the lighting and a reference to the scene, which must
// outlive it.
class Shader {
 public:
  // Throws InvalidArgument (Lighting::validate) for an invalid lighting.
  Shader(const Scene& scene, Lighting lighting);
  Shader(Scene&&, Lighting) = delete;  // would dangle

  // The shading (per-channel factor on albedo) at a surface point with unit normal `normal`
  // (facing the side that is lit and seen). Each light's colour multiplies a scalar, so white
  // lights give bit-identical channels.
  Eigen::Vector3f shading(const Eigen::Vector3f& point, const Eigen::Vector3f& normal) const;
  // Only the lights' part (ambient left out), each sample weighted by its visibility.
  Eigen::Vector3f direct(const Eigen::Vector3f& point, const Eigen::Vector3f& normal) const;

  const Scene& scene() const { return scene_; }
  const Lighting& lighting() const { return lighting_; }

  // The offset along the normal from which shadow rays leave a surface point.
  static float shadow_offset(const Eigen::Vector3f& point);

 private:
  struct PositionSample {
    Eigen::Vector3f position;
    Eigen::Vector3f emitter_normal;  // zero: emits equally in all directions (point light)
    Eigen::Vector3f weight;
  };
  // The samples of one light: positions_[first, first + count), all inside `bounds`.
  struct PositionGroup {
    std::size_t first = 0;
    std::size_t count = 0;
    Aabb bounds;
  };
  struct DirectionSample {
    Eigen::Vector3f direction;  // unit, toward the light
    Eigen::Vector3f weight;
    bool shadowed;
  };

  const Scene& scene_;
  Lighting lighting_;
  std::vector<PositionSample> positions_;
  std::vector<PositionGroup> groups_;
  std::vector<DirectionSample> directions_;
};

}  // namespace intrinsic::synth
