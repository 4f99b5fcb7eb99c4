#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "intrinsic/core/camera.hpp"
#include "intrinsic/core/image.hpp"
#include "intrinsic/core/pose.hpp"
#include "intrinsic/io/stroke_file.hpp"
#include "intrinsic/solver/intrinsic_options.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"
#include "intrinsic/strokes/brush.hpp"
#include "intrinsic/strokes/flood_fill.hpp"
#include "intrinsic/strokes/stroke_map.hpp"
#include "intrinsic/strokes/stroke_table.hpp"
#include "intrinsic/tracking/reconstruction.hpp"
#include "intrinsic/volume/mesh.hpp"
#include "intrinsic/volume/raycast.hpp"

namespace intrinsic::video {

struct VideoOptions {
  static solver::IntrinsicOptions default_solver_options() {
    solver::IntrinsicOptions options;
    options.w_stab = 30.0f;
    return options;
  }

  // Tracking, geometry and the attribute channels (forced on: the loop stores reflectance and
  // stroke ids per voxel).
  tracking::ReconstructionOptions reconstruction;
  // The per-frame decomposition (eq. 3-8), used as it is for frames without a model (the first
  // one, or every one without fusion). w_stab (eq. 8's w_s) is 30, not the paper's 10
  // (docs/video.md says why).
  solver::IntrinsicOptions solver = default_solver_options();
  // Pyramid levels for frames whose reflectance starts from the fused model (section 7): the
  // coarse levels exist to spread a cold start's initialisation, which the model replaces
  // (0: solver.levels).
  int warm_levels = 0;
  // IRLS iterations per level for those frames (0: solver.irls_iterations).
  int warm_irls_iterations = 0;
  // Fuse each frame's reflectance into the volume and use the model for stabilisation and
  // initialisation (false: every frame is decomposed on its own, the per-frame baseline).
  bool fusion = true;
  // Rasterise the strokes stored in the volume into each frame (false: ignore them).
  bool strokes = true;
  // B(x) ramps linearly from 0 to 1 as the model's interpolated reflectance weight goes from 0
  // to this many fused frames: a model seen once is trusted less than one seen often.
  float full_confidence_weight = 4.0f;
  // B(x) = 0, and the pixel is not fused, where a 4-neighbour's depth differs by more than this
  // fraction of the pixel's depth (a depth discontinuity: colours of two surfaces mix there).
  float discontinuity = 0.03f;
  // With given poses (no ICP, so no outlier mask), a pixel whose input depth differs from the
  // model's by more than this (metres) is foreground. Tracked frames use ICP's pruning rule.
  float foreground_distance = 0.15f;
  // The flood fill of strokes with fill = true (section 5.2).
  strokes::FloodFillOptions fill;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// Wall-clock seconds of each stage of one frame.
struct StageSeconds {
  double track = 0.0;       // ICP, with the model ray-cast it tracks against
  double raycast = 0.0;     // the model seen from the frame's pose: reflectance, stroke ids
  double stroke_map = 0.0;  // B(x) and the strokes rasterised into the frame
  double decompose = 0.0;
  double fuse = 0.0;        // reflectance fusion and geometry integration
  double total = 0.0;
};

struct FrameResult {
  std::int64_t index = 0;
  Rigid3f world_from_camera = Rigid3f::Identity();
  bool tracked = false;  // ICP ran (not for the first frame or a given pose)
  tracking::TrackingStatus tracking = tracking::TrackingStatus::kOk;
  bool lost() const { return tracked && tracking != tracking::TrackingStatus::kOk; }
  // The decomposition: albedo (RGB), shading (grey), log layers and the solver's summary.
  solver::IntrinsicResult decomposition;
  strokes::StrokeMap strokes;  // the strokes this view sees (ids are the stroke table's)
  ImageF confidence;           // B(x) of eq. 8; empty when no model was used
  ImageU8 foreground;          // 1 where the pixel is foreground (ICP outlier); empty for the first frame
  bool warm = false;           // started from the fused model
  std::int64_t model_pixels = 0;  // pixels with B > 0
  std::int64_t fused_pixels = 0;  // pixels whose reflectance was fused
  bool integrated = false;        // fused into the volume (not when tracking was lost)
  StageSeconds seconds;

  std::string brief() const;
};

struct StrokeResult {
  std::uint8_t id = 0;
  strokes::BrushSummary brush;
  std::optional<strokes::FloodFillSummary> fill;  // for fill strokes

  std::string brief() const;
};

// The intrinsic video of a static scene (Meka et al. 2017): each frame is tracked against the
// voxel-hashed model, the model's fused log-reflectance, confidence and strokes are projected
// into it, it is decomposed with strokes and stabilisation (eq. 3-8) starting from the fused
// reflectance, and its reflectance is fused back into the voxels it sees with the geometry.
// Strokes drawn on any view are stored per voxel and reach every frame that sees them.
//
// Live use: feed frames with add_frame and add strokes with add_stroke at any time; a stroke
// takes effect from the next frame on. Offline (the paper's two phases, as intrinsic-rgbd does
// it): a first pass over the frames, the strokes placed on their views, freeze_geometry(), and a
// second pass at the first pass's poses. Not thread-safe: one caller at a time.
class IntrinsicVideo {
 public:
  // The first frame is placed at `first_world_from_camera`.
  IntrinsicVideo(const PinholeCamera& camera, const VideoOptions& options = {},
                 const Rigid3f& first_world_from_camera = Rigid3f::Identity());
  ~IntrinsicVideo();
  IntrinsicVideo(IntrinsicVideo&&) noexcept;
  IntrinsicVideo& operator=(IntrinsicVideo&&) noexcept;

  // One frame: linear RGB (3 channels) and depth (metres, 0 = invalid) of the camera's size,
  // tracked by ICP unless `world_from_camera` is given (e.g. ground truth or a first pass).
  FrameResult add_frame(const ImageF& rgb, const ImageF& depth,
                        const std::optional<Rigid3f>& world_from_camera = std::nullopt);

  // Places a stroke drawn on the view at `world_from_camera` (the 3D brush over the model's
  // ray-cast depth there, then the flood fill when stroke.fill is set) and adds it to the stroke
  // table. Throws InvalidArgument when the table is full (kMaxStrokes strokes) or the stroke is
  // invalid; the volume is then unchanged.
  StrokeResult add_stroke(const io::Stroke& stroke, const Rigid3f& world_from_camera);

  // Stops geometry integration: later frames fuse only reflectance into the existing surface.
  void freeze_geometry() { geometry_frozen_ = true; }
  bool geometry_frozen() const { return geometry_frozen_; }

  const volume::TsdfVolume& volume() const { return reconstruction_.volume(); }
  const strokes::StrokeTable& stroke_table() const { return table_; }
  const PinholeCamera& camera() const { return reconstruction_.camera(); }
  const VideoOptions& options() const { return options_; }
  std::int64_t frames() const { return reconstruction_.frames(); }
  // The shading-free coloured model: the mesh with its fused reflectance and stroke ids.
  volume::TriangleMesh mesh() const;
  // The model seen from a pose: depth, normals, fused log-reflectance, stroke ids.
  volume::RaycastResult render(const Rigid3f& world_from_camera) const;

 private:
  struct Workspace;
  VideoOptions options_;
  tracking::Reconstruction reconstruction_;
  strokes::StrokeTable table_;
  solver::IntrinsicSolver cold_solver_;
  solver::IntrinsicSolver warm_solver_;
  std::unique_ptr<Workspace> workspace_;
  bool geometry_frozen_ = false;
};

}  // namespace intrinsic::video
