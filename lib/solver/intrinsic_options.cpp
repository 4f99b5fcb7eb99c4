#include "intrinsic/solver/intrinsic_options.hpp"

#include <cmath>
#include <sstream>

#include "intrinsic/core/error.hpp"

namespace intrinsic::solver {
namespace {

void check(bool ok, const char* field, double value, const char* rule) {
  if (!ok) {
    std::ostringstream message;
    message << "IntrinsicOptions." << field << " = " << value << ": must be " << rule;
    throw InvalidArgument(message.str());
  }
}

void check_non_negative(float value, const char* field) {
  check(std::isfinite(value) && value >= 0.0f, field, value, ">= 0 and finite");
}

}  // namespace

void IntrinsicOptions::validate() const {
  check_non_negative(w_reg, "w_reg");
  check_non_negative(w_user, "w_user");
  check_non_negative(w_stab, "w_stab");
  check_non_negative(w_sparsity, "w_sparsity");
  check_non_negative(w_global, "w_global");
  check_non_negative(w_shading, "w_shading");
  check_non_negative(w_chroma, "w_chroma");
  check(p > 0.0f && p <= 2.0f, "p", p, "in (0, 2]");
  check(delta >= 1e-6f && std::isfinite(delta), "delta", delta, ">= 1e-6 and finite");
  check_non_negative(chroma_sharpness, "chroma_sharpness");
  check_non_negative(shading_floor, "shading_floor");
  check(chroma_bin_size > 0.0f && chroma_bin_size <= 1.0f, "chroma_bin_size", chroma_bin_size, "in (0, 1]");
  check(saturation > 0.0f, "saturation", saturation, "> 0");
  check_non_negative(dark, "dark");
  check(unreliable_fit_weight >= 0.0f && unreliable_fit_weight <= 1.0f, "unreliable_fit_weight",
        unreliable_fit_weight, "in [0, 1]");
  check(levels >= 1 && levels <= 16, "levels", levels, "in [1, 16]");
  check(irls_iterations >= 1, "irls_iterations", irls_iterations, ">= 1");
  check(pcg_iterations >= 1, "pcg_iterations", pcg_iterations, ">= 1");
  check(min_level_side >= 2, "min_level_side", min_level_side, ">= 2");
  check(tile_size >= 4 && tile_size <= 256, "tile_size", tile_size, "in [4, 256]");
  check(normalize_percentile > 0.0f && normalize_percentile <= 1.0f, "normalize_percentile",
        normalize_percentile, "in (0, 1]");
}

std::string IntrinsicOptions::to_string() const {
  std::ostringstream out;
  out << "w_r=" << w_reg << " w_u=" << w_user << " w_s=" << w_stab << " w_p=" << w_sparsity
      << " w_g=" << w_global << " w_m=" << w_shading << " w_c=" << w_chroma << " p=" << p
      << " delta=" << delta << " chroma_sharpness=" << chroma_sharpness
      << " shading_floor=" << shading_floor << " chroma_bin_size=" << chroma_bin_size
      << " levels=" << levels << " irls=" << irls_iterations << " pcg=" << pcg_iterations
      << " tile=" << tile_size << " aux="
      << (auxiliary_update == AuxiliaryUpdate::kFlipFlop ? "flip-flop" : "flip-flop+stroke-correction");
  return out.str();
}

}  // namespace intrinsic::solver
