// intrinsic-eval: scores a decomposition (a layers EXR) against ground truth and prints one JSON
// object with every metric to stdout.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/tool_main.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/eval/decomposition_errors.hpp"
#include "intrinsic/eval/whdr.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/layers.hpp"

namespace {

using namespace intrinsic;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

std::string size_of(const ImageF& image) {
  return std::to_string(image.width()) + "x" + std::to_string(image.height());
}

// A ground-truth layer: colour channels only (an alpha channel is dropped), the size of the
// prediction.
ImageF read_truth(const char* flag, const fs::path& path, std::optional<ColorEncoding> encoding,
                  const ImageF& prediction, const fs::path& prediction_path) {
  ImageF image = io::read_image(path, encoding);
  if (image.channels() == 2 || image.channels() == 4) {
    // Grey + alpha or RGB + alpha.
    ImageF colour(image.width(), image.height(), image.channels() - 1);
    for (std::size_t i = 0; i < image.pixel_count(); ++i)
      for (int c = 0; c < colour.channels(); ++c)
        colour.data()[i * colour.channels() + c] = image.data()[i * image.channels() + c];
    image = std::move(colour);
  }
  if (image.channels() != 1 && image.channels() != 3)
    throw InvalidArgument(std::string(flag) + " " + path.string() + " has " + std::to_string(image.channels()) +
                          " channels; expected 1 (grey) or 3 (RGB)");
  if (!image.same_size(prediction))
    throw InvalidArgument("size mismatch: " + std::string(flag) + " " + path.string() + " is " + size_of(image) +
                          " but --pred " + prediction_path.string() + " is " + size_of(prediction));
  return image;
}

// 1 where any colour channel of the file is non-zero, else 0.
ImageF read_mask(const fs::path& path, const ImageF& prediction, const fs::path& prediction_path) {
  const ImageU16 raw = io::read_image_u16(path);
  if (!raw.same_size(prediction))
    throw InvalidArgument("size mismatch: --mask " + path.string() + " is " + std::to_string(raw.width()) + "x" +
                          std::to_string(raw.height()) + " but --pred " + prediction_path.string() + " is " +
                          size_of(prediction));
  const int colour_channels = raw.channels() == 2 || raw.channels() == 4 ? raw.channels() - 1 : raw.channels();
  ImageF mask(raw.width(), raw.height(), 1, 0.0f);
  for (std::size_t i = 0; i < raw.pixel_count(); ++i)
    for (int c = 0; c < colour_channels; ++c)
      if (raw.data()[i * raw.channels() + c] != 0) mask.data()[i] = 1.0f;
  return mask;
}

json optional_number(const std::optional<double>& value) { return value ? json(*value) : json(nullptr); }

int run_image(const fs::path& pred, const fs::path& albedo_path, const fs::path& shading_path,
              const std::optional<fs::path>& mask_path, std::optional<ColorEncoding> encoding, bool brief) {
  const io::IntrinsicLayers layers = io::read_layers(pred);
  const ImageF truth_albedo = read_truth("--albedo", albedo_path, encoding, layers.albedo, pred);
  const ImageF truth_shading = read_truth("--shading", shading_path, encoding, layers.albedo, pred);
  const ImageF mask = mask_path ? read_mask(*mask_path, layers.albedo, pred) : ImageF();
  const eval::DecompositionErrors e =
      eval::evaluate_decomposition(truth_albedo, truth_shading, layers.albedo, layers.shading, mask);
  if (brief) {
    std::cout << e.brief() << "\n";
    return 0;
  }
  const json out = {
      {"prediction", pred.string()},
      {"width", layers.albedo.width()},
      {"height", layers.albedo.height()},
      {"evaluated_pixels", e.evaluated_pixels},
      {"albedo",
       {{"mse", e.albedo_mse},
        {"si_mse", e.albedo_si_mse},
        {"lmse", e.lmse.albedo_lmse},
        {"lmse_per_channel", e.lmse.albedo_lmse_per_channel}}},
      {"shading",
       {{"mse", e.shading_mse},
        {"si_mse", e.shading_si_mse},
        {"lmse", e.lmse.shading_lmse},
        {"lmse_per_channel", e.lmse.shading_lmse_per_channel}}},
      {"mit_lmse", e.lmse.lmse},
      {"mit_lmse_per_channel", e.lmse.lmse_per_channel},
  };
  std::cout << out.dump(2) << "\n";
  return 0;
}

int run_whdr(const fs::path& pred, const fs::path& judgements_path, double delta) {
  const io::IntrinsicLayers layers = io::read_layers(pred);
  const eval::Judgements judgements = eval::read_judgements(judgements_path);
  const eval::WhdrResult r = eval::whdr(layers.albedo, judgements, {.delta = delta});
  const json out = {
      {"prediction", pred.string()},
      {"judgements", judgements_path.string()},
      {"delta", delta},
      {"whdr", optional_number(r.whdr)},
      {"whdr_equal", optional_number(r.whdr_equal)},
      {"whdr_inequal", optional_number(r.whdr_inequal)},
      {"comparisons_counted", r.comparisons_counted},
      {"comparisons_skipped", r.comparisons_skipped},
      {"weight_sum", r.weight_sum},
  };
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Scores an intrinsic decomposition and prints one JSON object with every metric to stdout.\n"
      "The prediction is a layers EXR as the intrinsic-* tools write it (albedo.R/G/B, shading.R/G/B).",
      "intrinsic-eval"};
  app.require_subcommand(1);
  intrinsic::tools::add_threads_option(app);
  app.fallthrough();

  fs::path pred, albedo, shading, judgements;
  std::optional<fs::path> mask;
  std::string gt_encoding = "auto";
  bool brief = false;
  double delta = 0.10;

  app.footer(
      "Examples:\n"
      "  intrinsic-eval image --pred out.exr --albedo gt_albedo.exr --shading gt_shading.exr --mask mask.png\n"
      "  intrinsic-eval whdr --pred out.exr --judgements 12345.json");

  CLI::App* image = app.add_subcommand("image", "Score albedo and shading against ground-truth images");
  image->footer(
      "Prints: albedo and shading {mse, si_mse, lmse, lmse_per_channel}, mit_lmse, mit_lmse_per_channel,\n"
      "evaluated_pixels. si_mse fits one least-squares scale per channel; LMSE is Grosse et al. 2009\n"
      "(20 px windows, shift 10, one scale per window, normalised by the truth's energy) on the grey\n"
      "(channel mean) images, and per channel; mit_lmse = 0.5 LMSE(albedo) + 0.5 LMSE(shading).\n"
      "Grey ground-truth shading is compared against each channel of the prediction. The prediction's\n"
      "own mask.Y layer is not used.");
  image->add_option("--pred", pred, "The decomposition, a layers EXR")->required()->check(CLI::ExistingFile);
  image->add_option("--albedo", albedo, "Ground-truth albedo image (EXR: linear; PNG: see --gt-encoding)")
      ->required()
      ->check(CLI::ExistingFile);
  image->add_option("--shading", shading, "Ground-truth shading image, grey or RGB")->required()->check(CLI::ExistingFile);
  image->add_option("--mask", mask, "Evaluate only where this PNG is non-zero (default: every pixel)")
      ->check(CLI::ExistingFile);
  image->add_option("--gt-encoding", gt_encoding,
                    "How ground-truth pixel values map to linear: auto (EXR/float linear, PNG/JPEG sRGB), linear, "
                    "srgb. The MIT intrinsic images PNGs are linear.")
      ->check(CLI::IsMember({"auto", "linear", "srgb"}))
      ->capture_default_str();
  image->add_flag("--brief", brief, "Print one line of text instead of JSON");

  CLI::App* whdr = app.add_subcommand("whdr", "Score the albedo against an Intrinsic Images in the Wild judgement file");
  whdr->footer(
      "Prints: whdr (Bell et al. 2014), whdr_equal and whdr_inequal (over the comparisons humans judged\n"
      "equal, or one darker), comparisons_counted, comparisons_skipped, weight_sum. A score is null when\n"
      "no comparison counts (judgements need a darker answer, a positive weight and opaque points).");
  whdr->add_option("--pred", pred, "The decomposition, a layers EXR")->required()->check(CLI::ExistingFile);
  whdr->add_option("--judgements", judgements, "The photo's judgement JSON file")->required()->check(CLI::ExistingFile);
  whdr->add_option("--delta", delta, "Ratio threshold between 'equal' and 'darker'")
      ->capture_default_str()
      ->check(tools::kNonNegativeNumber);

  return intrinsic::tools::run_tool(app, argc, argv, [&] {
    if (image->parsed()) {
      const std::map<std::string, std::optional<ColorEncoding>> encodings = {
          {"auto", std::nullopt}, {"linear", ColorEncoding::kLinear}, {"srgb", ColorEncoding::kSrgb}};
      return run_image(pred, albedo, shading, mask, encodings.at(gt_encoding), brief);
    }
    return run_whdr(pred, judgements, delta);
  });
}
