#pragma once
/// A morph whose topology changes over time, as `genusmap morph` exports it and `genusmap refine`
/// refines it: one morph target shared by every part, parts shown over runs of keyframes. Written
/// by write_morph_animation_gltf() (gltf_morph_animation_writer.h), read back by
/// read_morph_animation_gltf() (gltf_morph_animation_reader.h).
#include <cstddef>
#include <string>
#include <vector>

#include "mesh.h"
#include "surface_attributes.h"

namespace genusmap::io {

/// One glTF mesh: its vertices at morph weight 0 and at weight 1, and triangles.
struct MorphPart {
  std::vector<double> base;            ///< 3 per vertex: positions at weight 0
  std::vector<double> target;          ///< 3 per vertex: positions at weight 1
  std::vector<double> base_normals;    ///< 3 per vertex, unit; empty: computed from `base`
  std::vector<double> target_normals;  ///< 3 per vertex, unit; empty: computed from `target`
  std::vector<Index> triangles;        ///< 3 per face, counter-clockwise seen from outside
  std::size_t first = 0, last = 0;     ///< keyframes it is shown at (not used for the fixed part)
  /// Attributes of both inputs (empty when the inputs have none; then the part is written exactly
  /// as without them). A vertex where either input has a seam is one vertex per side here, with
  /// the same positions and normals, so the parts stay watertight.
  std::vector<double> uv_source;     ///< 2 per vertex: the source's UV set 0 (TEXCOORD_0)
  std::vector<double> uv_target;     ///< 2 per vertex: the target's UV set 0 at the mapped point (TEXCOORD_1)
  std::vector<double> color_base;    ///< 4 per vertex: RGBA at weight 0 (COLOR_0)
  std::vector<double> color_target;  ///< 4 per vertex: RGBA at weight 1 (empty: colours do not morph)
};

/// Materials of the two inputs. The mesh uses the source's; the target's is in the file as well
/// (KHR_materials_variants: variant "source" and variant "target"), its texture reading TEXCOORD_1.
struct MorphMaterials {
  bool has_source = false, has_target = false;
  SurfaceMaterial source, target;
  /// Texture images in the file (GLB buffer or data URI); otherwise referenced by a URI relative
  /// to the output's folder.
  bool embed_textures = false;
};

struct MorphAnimation {
  std::string name = "morph";    ///< the animation's and the target's name
  MorphPart fixed;               ///< shown at all times (may have no faces: then no node)
  std::vector<MorphPart> parts;  ///< each shown over its keyframes first..last
  std::vector<double> times;     ///< seconds, one per keyframe, times[0] = 0 (any >= 0 is taken),
                                 ///< strictly increasing also once rounded to float
  std::vector<double> weights;   ///< morph weight at each time (LINEAR in between), in [0, 1]
  MorphMaterials materials;      ///< none by default
};

}  // namespace genusmap::io
