#pragma once
/// Both inputs' UVs, colours and materials, and what the map made of them: shared by `map` (its
/// metamesh file) and `morph` (the animation, keyframe files and preview).
#include <chrono>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "metamesh_attributes.h"
#include "morph_animation.h"

namespace genusmap::cli {

struct InputAttributes {
  SurfaceAttributes source, target;
  MetameshAttributes on_metamesh;                ///< empty when neither input has UVs or colours
  std::unique_ptr<SurfaceCharts> target_charts;  ///< when the target has UVs or colours
  double seconds = 0;                            ///< carrying them onto the metamesh

  bool any() const { return !source.empty() || !target.empty(); }

  /// Carries both inputs' UVs and colours onto the metamesh (and the target's charts, for the cuts
  /// along its seams).
  void carry(const Metamesh& metamesh) {
    const auto start = std::chrono::steady_clock::now();
    on_metamesh = transfer_attributes(metamesh, source, target);
    if (!on_metamesh.uv_target.empty() || !on_metamesh.color_target.empty())
      target_charts = std::make_unique<SurfaceCharts>(target);
    seconds = seconds_since(start);
  }

  io::MorphMaterials materials(bool embed) const {
    io::MorphMaterials m;
    m.has_source = source.has_material;
    m.has_target = target.has_material;
    m.source = source.material;
    m.target = target.material;
    m.embed_textures = embed;
    return m;
  }

  /// The report's `attributes`: per input what it has, and the seconds it took to carry them.
  nlohmann::json json() const {
    auto input = [](const SurfaceAttributes& a) {
      nlohmann::json j{{"uv_sets", int(a.has_uv(0)) + int(a.has_uv(1))}, {"vertex_colors", a.has_color()}};
      if (a.has_material) {
        j["material"] = {
            {"name", a.material.name},
            {"texture", a.material.texture_path.empty() ? (a.material.texture_bytes.empty() ? "" : "embedded")
                                                        : a.material.texture_path}};
      }
      return j;
    };
    return {{"source", input(source)}, {"target", input(target)}, {"seconds", seconds}};
  }
};

}  // namespace genusmap::cli
