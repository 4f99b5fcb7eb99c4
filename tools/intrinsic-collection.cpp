// intrinsic-collection: coherent intrinsic images of the photos of a COLMAP reconstruction
// (Laffont et al. 2012), and lighting transfer between its photos.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/output_folder.hpp"
#include "common/progress.hpp"
#include "common/tool_main.hpp"
#include "intrinsic/collection/coherent_decomposition.hpp"
#include "intrinsic/collection/collection_loader.hpp"
#include "intrinsic/collection/lighting_transfer.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"
#include "intrinsic/io/atomic_file.hpp"
#include "intrinsic/io/colmap.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"

namespace fs = std::filesystem;
using namespace intrinsic;
using json = nlohmann::ordered_json;

namespace {

struct Settings {
  fs::path model, images, output, dense, shading_prior;
  std::string decompose = "all";
  std::string solver = "auto";
  std::string grey_target = "single-image";
  bool srgb = false;
  bool skip_missing = false;
  bool previews = true;
  collection::LoadOptions load;
  collection::CoherentOptions options;
  // transfer
  std::string from, to;
};

// How the photos' 8-bit values map to linear (--srgb).
ColorEncoding photo_encoding(const Settings& settings) {
  return settings.srgb ? ColorEncoding::kSrgb : ColorEncoding::kGamma22;
}

using Clock = std::chrono::steady_clock;

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream stream(text);
  for (std::string name; std::getline(stream, name, ',');)
    if (!name.empty()) names.push_back(name);
  return names;
}

// Stage lines and progress bars on stderr for the library's progress callback.
class StageProgress {
 public:
  void operator()(const std::string& stage, std::size_t done, std::size_t total) {
    if (stage != stage_) {
      bar_.reset();
      stage_ = stage;
      if (total <= 1) {
        std::cerr << stage << "...\n";
        return;
      }
      bar_ = std::make_unique<tools::Progress>(stage, total);
    }
    if (bar_ && done > done_) bar_->advance(done - done_);
    done_ = bar_ ? done : 0;
  }

 private:
  std::string stage_;
  std::size_t done_ = 0;
  std::unique_ptr<tools::Progress> bar_;
};

// The photo's prior from DIR/<photo stem>.exr: the shading.* channels of a layers file (as
// intrinsic-image writes), or else the image itself (grey or RGB, linear), at the photo file's size.
void attach_shading_prior(const fs::path& folder, const io::ColmapModel& model, collection::CollectionPhoto& photo) {
  const fs::path file = folder / (fs::path(photo.name).stem().string() + ".exr");
  const io::ImageInfo info = io::read_image_info(file);
  const bool layers = std::find(info.channel_names.begin(), info.channel_names.end(), "shading.R") != info.channel_names.end();
  const ImageF shading = layers ? io::read_layers(file).shading : io::read_rgb(file);
  const io::ColmapCamera& camera = model.cameras.at(model.images.at(photo.image_id).camera_id);
  try {
    photo.shading_prior = collection::to_working_geometry(shading, camera, photo);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("--shading-prior " + file.string() + ": " + e.what());
  }
}

collection::PhotoCollection load(Settings& settings, const std::vector<std::string>& decompose,
                                 collection::LoadSummary& summary) {
  settings.load.encoding = photo_encoding(settings);
  settings.load.skip_missing_images = settings.skip_missing;
  settings.load.decompose = decompose;
  if (!settings.dense.empty()) settings.load.dense_points = settings.dense;
  settings.options.illumination.linear_solver.kind = collection::parse_linear_solver_kind(settings.solver);
  if (!settings.shading_prior.empty()) settings.grey_target = "shading-prior";
  settings.options.illumination.grey_target = collection::parse_grey_target(settings.grey_target);
  std::cerr << "loading " << settings.model.string() << " and " << settings.images.string() << "\n";
  const io::ColmapModel model = io::read_colmap_model(settings.model);
  collection::PhotoCollection photos = collection::load_photo_collection(model, settings.images, settings.load, &summary);
  if (!settings.shading_prior.empty())
    for (const int k : photos.decomposed) attach_shading_prior(settings.shading_prior, model, photos.photos[k]);
  return photos;
}

std::map<std::string, std::string> metadata(const Settings& settings, const std::string& photo) {
  std::map<std::string, std::string> meta = {
      {"method", "coherent intrinsic images (Laffont et al. 2012)"},
      {"photo", photo},
      {"model", settings.model.string()},
      {"max_size", std::to_string(settings.load.max_size)},
      {"encoding", std::string(to_string(photo_encoding(settings)))},
      {"ambient_occlusion", settings.options.ambient_occlusion ? "on" : "off"},
      {"sweeps", std::to_string(settings.options.illumination.sweeps)},
      {"grey_target", settings.grey_target},
      {"pair_inlier_exponent", (std::ostringstream() << settings.options.illumination.pair_inlier_exponent).str()},
      {"illumination_normalisation", settings.grey_target == "luminance"
                                         ? "scale set by the eq. 12 grey term (illumination ~ mean of RGB)"
                                         : "scale set by the eq. 12 grey term (median grey reflectance ~ 1)"}};
  if (!settings.shading_prior.empty()) meta["shading_prior"] = settings.shading_prior.string();
  return meta;
}

void write_layers(const fs::path& exr, const ImageF& input, const ImageF& albedo, const ImageF& shading,
                  std::map<std::string, std::string> meta, bool previews) {
  io::IntrinsicLayers layers;
  layers.input = input;
  layers.albedo = albedo;
  layers.shading = shading;
  layers.metadata = std::move(meta);
  io::write_layers(exr, layers);
  if (!previews) return;
  try {
    io::write_previews(exr.parent_path() / exr.stem(), layers);
  } catch (...) {
    // All or nothing: an EXR without its previews would pass for a whole result.
    std::error_code ignored;
    for (const char* suffix : {".exr", ".input.png", ".albedo.png", ".shading.png"})
      fs::remove(exr.parent_path() / (exr.stem().string() + suffix), ignored);
    throw;
  }
}

// A solve stopped by its iteration limit still gives a usable result: written, with a warning.
void warn_unless_converged(const Termination& termination) {
  if (termination.type != TerminationType::kConvergence)
    std::cerr << "warning: " << termination.message << "; the last iterates are kept\n";
}

json report_json(const Settings& settings, const collection::PhotoCollection& photos, const collection::LoadSummary& load,
                 const collection::CoherentResult& result, double load_seconds, double write_seconds,
                 double total_seconds) {
  const collection::CoherentSummary& s = result.summary;
  json stages = json::object();
  stages["load"] = load_seconds;
  for (const auto& [name, seconds] : s.stage_seconds) stages[name] = seconds;
  stages["write"] = write_seconds;
  stages["total"] = total_seconds;
  json decomposed = json::array();
  for (const int k : photos.decomposed) decomposed.push_back(photos.photos[k].name);
  return {
      {"model", settings.model.string()},
      {"images", settings.images.string()},
      {"threads", thread_count()},
      {"max_size", settings.load.max_size},
      {"encoding", std::string(to_string(photo_encoding(settings)))},
      {"ambient_occlusion", settings.options.ambient_occlusion},
      {"table1",
       {{"Nd", s.counts.decomposed},
        {"Nr", s.counts.ratio_images},
        {"Prec", s.counts.reconstructed},
        {"Psel", s.counts.selected},
        {"Ccand", s.counts.candidate_pairs},
        {"Cpair", s.counts.reliable_pairs},
        {"Ccoher", s.counts.coherence}}},
      {"details",
       {{"points_in_model", load.points_in_model},
        {"points_unobserved", load.points_without_observations},
        {"missing_images", load.missing_images},
        {"non_finite_pixels", load.non_finite_pixels},
        {"lens_distortion", load.distorted},
        {"points_dropped_on_edges", s.resampling.dropped_on_edges},
        {"points_dropped_over_limit", s.resampling.dropped_over_limit},
        {"grid_cells", s.grid_cells},
        {"scene_extent", s.scene_extent},
        {"pairs_rejected_too_few", s.pairs_rejected_too_few},
        {"pairs_rejected_spread", s.pairs_rejected_spread},
        {"pairwise_terms", s.illumination.pairwise_terms},
        {"coherence_terms", s.illumination.coherence_terms},
        {"illumination_pixels_set_to_grey_target", s.illumination.non_positive_pixels},
        {"linear_solver", s.illumination.direct ? "cholmod" : "pcg"},
        {"cg_iterations", s.illumination.cg_iterations}}},
      {"termination", {{"type", to_string(s.termination().type)}, {"message", s.termination().message}}},
      {"energy_per_sweep", s.illumination.energy},
      {"seconds", stages},
      {"decomposed", decomposed},
  };
}

// Decomposes the photos and writes them and the report into `output`.
void decompose(Settings& settings, const Clock::time_point begin, const fs::path& output) {
  const std::vector<std::string> names = settings.decompose == "all" ? std::vector<std::string>{} : split_list(settings.decompose);
  collection::LoadSummary load_summary;
  const collection::PhotoCollection photos = load(settings, names, load_summary);
  const double load_seconds = seconds_since(begin);
  if (!load_summary.missing_images.empty())
    std::cerr << "warning: skipped " << load_summary.missing_images.size() << " registered images missing on disk\n";
  for (const auto& [name, count] : load_summary.non_finite_pixels)
    std::cerr << "warning: " << (settings.images / name).string() << ": " << count
              << " pixels with a NaN or infinite channel, read as black\n";
  StageProgress progress;
  const collection::CoherentResult result = collection::decompose_collection(
      photos, settings.options, [&](const std::string& stage, std::size_t done, std::size_t total) { progress(stage, done, total); });
  warn_unless_converged(result.summary.termination());

  const Clock::time_point write_start = Clock::now();
  std::set<std::string> stems;
  for (std::size_t k = 0; k < photos.decomposed.size(); ++k) {
    const collection::CollectionPhoto& photo = photos.photos[photos.decomposed[k]];
    const std::string stem = fs::path(photo.name).stem().string();
    if (!stems.insert(stem).second) throw InvalidArgument("two decomposed photos share the file stem " + stem);
    write_layers(output / (stem + ".exr"), photo.radiance, result.albedo[k], result.illumination[k],
                 metadata(settings, photo.name), settings.previews);
  }
  const double write_seconds = seconds_since(write_start);
  const json report = report_json(settings, photos, load_summary, result, load_seconds, write_seconds, seconds_since(begin));
  io::write_text_atomically(output / "report.json", report.dump(2) + "\n");
  std::cerr << result.summary.brief() << "\n";
}

int run_decompose(Settings& settings) {
  const Clock::time_point begin = Clock::now();
  // Written beside the output folder and moved into it once whole: a failed run (a full disk)
  // adds nothing to it; files of earlier runs stay.
  tools::StagedFolder staged(settings.output, tools::StagedFolder::Existing::kMerge);
  try {
    decompose(settings, begin, staged.path());
    staged.commit();
  } catch (const std::exception& e) {
    throw Error(staged.for_target(e.what()));
  }
  return 0;
}

int run_transfer(Settings& settings) {
  const std::vector<std::string> targets = split_list(settings.to);
  if (targets.empty()) throw InvalidArgument("--to: no photo named");
  std::vector<std::string> names = targets;
  names.push_back(settings.from);
  // Several targets go to a folder, staged as decompose's is; one goes to its file (and previews).
  const bool folder = targets.size() > 1;
  std::optional<tools::StagedFolder> staged;
  if (folder) staged.emplace(settings.output, tools::StagedFolder::Existing::kMerge);
  collection::LoadSummary load_summary;
  const collection::PhotoCollection photos = load(settings, names, load_summary);
  StageProgress progress;
  const collection::CoherentResult result = collection::decompose_collection(
      photos, settings.options, [&](const std::string& stage, std::size_t done, std::size_t total) { progress(stage, done, total); });
  warn_unless_converged(result.summary.termination());
  const auto slot_of = [&](const std::string& name) {
    for (std::size_t k = 0; k < photos.decomposed.size(); ++k)
      if (photos.photos[photos.decomposed[k]].name == name) return static_cast<int>(k);
    throw InvalidArgument(name + " is not among the decomposed photos");
  };
  const int source = slot_of(settings.from);
  try {
    for (const std::string& target_name : targets) {
      const int target = slot_of(target_name);
      const collection::TransferResult transfer = collection::transfer_lighting(
          photos, photos.decomposed[source], result.illumination[source], photos.decomposed[target], result.albedo[target]);
      warn_unless_converged(transfer.termination);
      std::map<std::string, std::string> meta = metadata(settings, target_name);
      meta["lighting_from"] = settings.from;
      meta["layers"] = "R,G,B = relit photo = albedo * shading (the transferred illumination)";
      const std::string file = fs::path(target_name).stem().string() + ".exr";
      write_layers(folder ? staged->path() / file : settings.output, transfer.relit, result.albedo[target],
                   transfer.illumination, meta, settings.previews);
      std::cerr << settings.from << " -> " << target_name << ": " << transfer.shared_points << " shared points, wrote "
                << (folder ? settings.output / file : settings.output).string() << "\n";
    }
    if (staged) staged->commit();
  } catch (const std::exception& e) {
    if (!staged) throw;
    throw Error(staged->for_target(e.what()));
  }
  return 0;
}

void add_common_options(CLI::App& app, Settings& s) {
  app.add_option("--model", s.model, "COLMAP model folder (cameras, images, points3D; .txt or .bin)")->check(CLI::ExistingDirectory);
  app.add_option("--images", s.images, "Folder of the photos the model names")->check(CLI::ExistingDirectory);
  app.add_option("--max-size", s.load.max_size, "Decompose at this long side (pixels)")->capture_default_str()->check(CLI::Range(8, 100000));
  app.add_flag("--srgb", s.srgb, "Decode 8-bit photos with the sRGB curve instead of gamma 2.2");
  app.add_flag("--ao", s.options.ambient_occlusion,
               "Correct the reflectance ratios for ambient occlusion (eq. 4); off by default: on sun-lit scenes and "
               "sparse models it made them worse (docs/collection.md)");
  app.add_option("--dense", s.dense, "COLMAP fused.ply (with .vis) to use instead of the sparse points; --model must then be the dense workspace's sparse model")
      ->check(CLI::ExistingFile);
  app.add_flag("--skip-missing-images", s.skip_missing, "Leave out registered images whose file is missing instead of failing");
  app.add_option("--sweeps", s.options.illumination.sweeps, "Block Gauss-Seidel sweeps after the initialisation")
      ->capture_default_str()->check(tools::kNonNegativeNumber);
  app.add_option("--seed", s.options.pairs.seed, "Seed of the pair sampling")->capture_default_str();
  app.add_option_function<double>(
         "--max-memory",
         [&s](double mb) { s.options.illumination.linear_solver.max_factor_bytes = static_cast<std::size_t>(mb * 1e6); },
         "Bound on the memory of the direct solver's sparse factors, all photos together (MB; 0 = none), the part "
         "that grows faster than the pixels: a photo whose factors would pass it is an error before they are "
         "allocated (then use --solver cg or a smaller --max-size)")
      ->default_val(0)
      ->check(tools::kNonNegativeNumber);
  app.add_option("--cg-max-iterations", s.options.illumination.linear_solver.cg_max_iterations,
                 "Iteration limit of each conjugate-gradient solve; a solve that reaches it keeps its last iterate "
                 "and the tool warns")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--solver", s.solver, "Per-image linear solver: auto (CHOLMOD for small photos, else PCG), cholmod, cg")
      ->capture_default_str()->check(CLI::IsMember({"auto", "cholmod", "cg"}));
  app.add_option("--grey-target", s.grey_target,
                 "What the eq. 12 grey term pulls unconstrained illumination towards: single-image (the\n"
                 "single-image solver's shading of the photo) or luminance (the paper's: the mean of RGB, which\n"
                 "leaves the albedo only chromaticity wherever no 3D point constrains it)")
      ->capture_default_str()->check(CLI::IsMember({"single-image", "luminance"}));
  app.add_option("--shading-prior", s.shading_prior,
                 "Folder of another method's shading of the photos, DIR/<photo stem>.exr at the photo's size (a\n"
                 "layers EXR such as intrinsic-image writes, or a grey or RGB linear EXR): the grey term's target\n"
                 "instead of the single-image solver's shading")
      ->check(CLI::ExistingDirectory)->excludes("--grey-target");
  app.add_option("--pair-inlier-exponent", s.options.illumination.pair_inlier_exponent,
                 "Each pair's term is weighted by its inlier fraction (its photos that agree with the median\n"
                 "ratio) to this power; 0 gives the paper's uniform weights")
      ->capture_default_str()->check(tools::kNonNegativeNumber);
  app.add_flag("!--no-previews", s.previews, "Do not write the sRGB PNG previews");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Decomposes the photos of a COLMAP reconstruction into coherent reflectance and RGB illumination\n"
      "(Laffont et al. 2012): reflectance ratios between pairs of 3D points, estimated robustly over all\n"
      "photos, constrain a per-photo illumination solve that also makes each point's reflectance agree\n"
      "across photos. Writes OUT/<photo stem>.exr (R,G,B input, albedo.*, shading.* = RGB illumination,\n"
      "radiance = albedo * shading), PNG previews and OUT/report.json (the paper's Table 1 counts, per-stage\n"
      "seconds, the energy after the initialisation and each sweep).",
      "intrinsic-collection"};
  Settings settings;
  add_common_options(app, settings);
  app.add_option("-o,--output", settings.output, "Output folder (transfer: the output EXR, or a folder for several --to)");
  app.add_option("--decompose", settings.decompose, "Photos to decompose: all, or a comma list of names as in the model")
      ->capture_default_str();
  intrinsic::tools::add_threads_option(app);
  app.footer(
      "Examples:\n"
      "  intrinsic-collection --model scene/sparse/0 --images scene/images -o out\n"
      "  intrinsic-collection --model scene/sparse/0 --images scene/images -o out --decompose a.jpg,b.jpg\n"
      "  intrinsic-collection transfer --model scene/sparse/0 --images scene/images --from a.jpg --to b.jpg -o b_relit.exr");

  CLI::App* transfer = app.add_subcommand(
      "transfer",
      "Relights photo(s) --to with the illumination of --from (Sec. 6.3): decomposes both, carries the\n"
      "illumination over the shared 3D points, propagates it with the smoothness prior and multiplies it\n"
      "with the target's reflectance. Several --to harmonise a set of photos to one lighting.");
  transfer->add_option("--from", settings.from, "The photo whose lighting is transferred")->required();
  transfer->add_option("--to", settings.to, "The photo (or comma list of photos) to relight")->required();
  transfer->fallthrough();

  return intrinsic::tools::run_tool(app, argc, argv, [&] {
    if (settings.model.empty() || settings.images.empty() || settings.output.empty())
      throw InvalidArgument("--model, --images and -o are required (see --help)");
    return transfer->parsed() ? run_transfer(settings) : run_decompose(settings);
  });
}
