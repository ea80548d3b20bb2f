// One keyframe of a morph animation as OBJ + MTL (see keyframe_obj_writer.h).
#include "keyframe_obj_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "errors.h"
#include "files.h"
#include "mesh_io.h"
#include "text_output.h"

namespace genusmap::io {

namespace {

const MorphMaterials& materials_of(const MorphAnimation& animation) { return animation.materials; }

bool has(const MorphMaterials& m, KeyframeSide side) {
  return side == KeyframeSide::source ? m.has_source : m.has_target;
}

const char* side_name(KeyframeSide side) { return side == KeyframeSide::source ? "source" : "target"; }

/// ".png" or ".jpg" for an embedded texture, by its MIME type or its bytes' signature.
std::string image_extension(const SurfaceMaterial& material) {
  const auto& b = material.texture_bytes;
  if (material.texture_mime == "image/jpeg" || (b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8)) return ".jpg";
  return ".png";
}

/// The MTL file's entry of `material` named `name`; writes an embedded texture beside the MTL.
std::string mtl_entry(const SurfaceMaterial& material, const std::string& name,
                      const std::filesystem::path& mtl_path) {
  std::string out = "newmtl " + name + "\n";
  if (!material.name.empty()) out += "# " + material.name + "\n";
  out += "Kd";
  for (std::size_t k = 0; k < 3; ++k) {
    out += ' ';
    detail::append_number(
        out, std::isfinite(material.base_color[k]) ? std::clamp(material.base_color[k], 0.0, 1.0) : 1.0);
  }
  out += '\n';
  if (material.base_color[3] < 1 && material.base_color[3] >= 0) {
    out += "d ";
    detail::append_number(out, material.base_color[3]);
    out += '\n';
  }
  if (!material.has_texture()) return out;
  const std::filesystem::path folder = std::filesystem::absolute(mtl_path).parent_path();
  std::filesystem::path texture;
  if (!material.texture_path.empty()) {
    texture = material.texture_path;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(texture, ec))
      throw IoError(file_message(mtl_path, "texture " + texture.string() + " not found"));
  } else {
    texture = folder / (mtl_path.stem().string() + "_" + name + image_extension(material));
    const std::string bytes(material.texture_bytes.begin(), material.texture_bytes.end());
    write_atomically(texture, [&](const std::filesystem::path& temporary) {
      detail::write_bytes(temporary, texture, bytes);
    });
  }
  std::error_code ec;
  std::filesystem::path relative = std::filesystem::relative(std::filesystem::absolute(texture), folder, ec);
  if (ec || relative.empty()) relative = std::filesystem::absolute(texture);
  out += "map_Kd " + relative.generic_string() + "\n";
  return out;
}

void check_keyframe_part(const MorphPart& part, const std::filesystem::path& path) {
  const std::size_t n = part.base.size() / 3;
  auto fits = [&](const std::vector<double>& values, std::size_t width) {
    return values.empty() || values.size() == width * n;
  };
  bool ok = part.base.size() % 3 == 0 && part.target.size() == part.base.size() && fits(part.uv_source, 2) &&
            fits(part.uv_target, 2) && fits(part.color_base, 4) &&
            (part.color_target.empty() || part.color_target.size() == part.color_base.size()) &&
            part.triangles.size() % 3 == 0;
  for (Index i : part.triangles) ok = ok && i < n;
  if (!ok) throw IoError(file_message(path, "internal error: a morph part's arrays do not fit together"));
}

}  // namespace

KeyframeSide keyframe_side(const MorphAnimation& animation, std::size_t keyframe) {
  const KeyframeSide by_weight =
      animation.weights.at(keyframe) < 0.5 ? KeyframeSide::source : KeyframeSide::target;
  const MorphMaterials& m = materials_of(animation);
  if (!has(m, by_weight) && (m.has_source || m.has_target))
    return by_weight == KeyframeSide::source ? KeyframeSide::target : KeyframeSide::source;
  return by_weight;
}

void write_keyframe_mtl(const MorphMaterials& materials, const std::filesystem::path& mtl_path) {
  std::string out = "# genusmap\n";
  if (materials.has_source) out += mtl_entry(materials.source, "source", mtl_path);
  if (materials.has_target) out += mtl_entry(materials.target, "target", mtl_path);
  write_atomically(mtl_path, [&](const std::filesystem::path& temporary) {
    detail::write_bytes(temporary, mtl_path, out);
  });
}

void write_keyframe_obj(const MorphAnimation& animation, std::size_t keyframe,
                        const std::filesystem::path& path, const std::filesystem::path& mtl_path) {
  if (keyframe >= animation.times.size() || keyframe >= animation.weights.size())
    throw IoError(file_message(path, "internal error: keyframe " + std::to_string(keyframe) + " of " +
                                         std::to_string(animation.times.size())));
  const double w = animation.weights[keyframe];
  const KeyframeSide side = keyframe_side(animation, keyframe);
  const MorphMaterials& materials = animation.materials;
  const bool with_material = materials.has_source || materials.has_target;

  std::vector<const MorphPart*> shown{&animation.fixed};
  for (const MorphPart& part : animation.parts)
    if (part.first <= keyframe && keyframe <= part.last) shown.push_back(&part);
  for (const MorphPart* part : shown) check_keyframe_part(*part, path);
  auto uv_of = [&](const MorphPart& part) -> const std::vector<double>& {
    return side == KeyframeSide::source ? part.uv_source : part.uv_target;
  };
  const bool uvs =
      std::any_of(shown.begin(), shown.end(), [&](const MorphPart* p) { return !uv_of(*p).empty(); });
  const bool colors =
      std::any_of(shown.begin(), shown.end(), [](const MorphPart* p) { return !p->color_base.empty(); });

  std::filesystem::path mtl = mtl_path;
  if (with_material && mtl.empty()) {
    mtl = path.parent_path() / (path.stem().string() + ".mtl");
    write_keyframe_mtl(materials, mtl);
  }

  // Welded by the exact morphed position, numbered in first use; every part vertex gets a `vt`.
  std::map<std::array<double, 3>, Index> welded;
  std::string vertices, texcoords, faces;
  Index vt_count = 0;
  for (const MorphPart* part : shown) {
    const std::size_t n = part->base.size() / 3;
    std::vector<Index> index(n, kInvalid);
    for (std::size_t v = 0; v < n; ++v) {
      std::array<double, 3> p;
      // The ends exactly: at weight 1 base + (target - base) can miss target by a rounding, and
      // the two copies of a target seam (one target position, two base positions) must weld.
      for (std::size_t k = 0; k < 3; ++k)
        p[k] = w == 0   ? part->base[3 * v + k]
               : w == 1 ? part->target[3 * v + k]
                        : part->base[3 * v + k] + w * (part->target[3 * v + k] - part->base[3 * v + k]);
      const auto [it, fresh] = welded.emplace(p, Index(welded.size()));
      index[v] = it->second;
      if (!fresh) continue;
      vertices += "v";
      for (double x : p) {
        vertices += ' ';
        detail::append_number(vertices, x);
      }
      if (colors) {
        for (std::size_t k = 0; k < 3; ++k) {
          double c = part->color_base.empty() ? 1.0 : part->color_base[4 * v + k];
          if (!part->color_target.empty()) c += w * (part->color_target[4 * v + k] - c);
          vertices += ' ';
          detail::append_number(vertices, std::clamp(c, 0.0, 1.0));
        }
      }
      vertices += '\n';
    }
    const std::vector<double>& uv = uv_of(*part);
    const Index vt_first = vt_count;
    if (uvs) {
      for (std::size_t v = 0; v < n; ++v) {
        texcoords += "vt ";
        // OBJ's v grows upwards, glTF's (and SurfaceAttributes') downwards.
        detail::append_number(texcoords, uv.empty() ? 0.0 : uv[2 * v]);
        texcoords += ' ';
        detail::append_number(texcoords, uv.empty() ? 0.0 : 1.0 - uv[2 * v + 1]);
        texcoords += '\n';
      }
      vt_count += Index(n);
    }
    for (std::size_t t = 0; t < part->triangles.size(); t += 3) {
      faces += 'f';
      for (std::size_t c = 0; c < 3; ++c) {
        const Index v = part->triangles[t + c];
        faces += ' ';
        detail::append_number(faces, index[v] + 1);
        if (uvs) {
          faces += '/';
          detail::append_number(faces, vt_first + v + 1);
        }
      }
      faces += '\n';
    }
  }

  std::string out = "# genusmap\n";
  if (with_material) {
    std::error_code ec;
    std::filesystem::path relative = std::filesystem::relative(
        std::filesystem::absolute(mtl), std::filesystem::absolute(path).parent_path(), ec);
    if (ec || relative.empty()) relative = std::filesystem::absolute(mtl);
    out += "mtllib " + relative.generic_string() + "\n";
  }
  out += vertices;
  out += texcoords;
  if (with_material) out += std::string("usemtl ") + side_name(side) + "\n";
  out += faces;
  write_atomically(
      path, [&](const std::filesystem::path& temporary) { detail::write_bytes(temporary, path, out); });
}

}  // namespace genusmap::io
