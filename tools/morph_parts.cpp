// `genusmap morph` of files with several parts (issue 20, item 3): every part of SRC and of DST
// is split off (mesh_parts.h), the parts are paired (part_pairing.h), each pair is mapped and
// morphed exactly as a file of one part is, and the animations are laid side by side in one file.
// A part without a partner shrinks to the point of the other file's surface nearest its centroid
// (a source part) or grows from it (a target part), and is hidden where it is collapsed.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include <tbb/parallel_invoke.h>

#include "commands.h"
#include "cross_parameterization.h"
#include "input_attributes.h"
#include "landmark_file.h"
#include "mesh_parts.h"
#include "mesh_validation.h"
#include "metamesh_attributes.h"
#include "morph_export.h"
#include "morph_parts.h"
#include "morph_scene.h"
#include "part_pairing.h"
#include "spatial_index.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// The parts of one file, each through the closed-surface gate (holes allowed), with its genus.
struct FileParts {
  std::vector<gm::Mesh> parts;
  std::vector<std::vector<gm::Index>> faces;          ///< per part: its faces in the file
  std::vector<std::vector<gm::Index>> part_vertices;  ///< per part: its vertices in the file, ascending
  std::vector<int> genus;
  /// per part: empty, or why it cannot be mapped (too few vertices for the pipeline): such a part
  /// is never paired, it shrinks or grows
  std::vector<std::string> unmappable;
  std::size_t vertices = 0;  ///< of the file as read
};

FileParts split_file(const std::string& path, const gm::io::ImportedMesh& file) {
  FileParts out;
  out.vertices = file.mesh.num_vertices();
  std::vector<gm::MeshPart> parts = closed_parts(path, file, &out.unmappable);
  if (parts.empty()) throw CommandError{kExitInvalidInput, gm::io::file_message(path, "has no faces")};
  for (gm::MeshPart& part : parts) {
    out.genus.push_back(gm::validate_mesh(part.mesh).genus.value_or(-1));
    out.parts.push_back(std::move(part.mesh));
    out.faces.push_back(std::move(part.face));
    out.part_vertices.push_back(std::move(part.vertex));
  }
  return out;
}

/// The landmark file of a morph of several parts, its "parts" checked against the part counts.
/// Landmark tunnels and holes name loops of one part and are not routed to the parts yet: a file
/// with them is refused (`"holes": []` is taken: no hole is paired automatically).
std::optional<gm::io::LandmarkFile> read_part_landmarks(const std::string& path, std::size_t source_parts,
                                                        std::size_t target_parts) {
  if (path.empty()) return std::nullopt;
  gm::io::LandmarkFile file;
  try {
    file = gm::io::read_landmark_file(path);
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
  if (!file.tunnels.empty() || (file.holes && !file.holes->empty()))
    throw CommandError{
        kExitInvalidInput,
        gm::io::file_message(path,
                             "tunnel and hole landmarks are not supported yet for files of several "
                             "parts (\"parts\" and \"vertices\" are)")};
  if (!file.parts) return file;
  std::set<gm::Index> sources, targets;
  for (std::size_t k = 0; k < file.parts->size(); ++k) {
    const auto [s, t] = (*file.parts)[k];
    const std::string name = "parts[" + std::to_string(k) + "]";
    if (s >= source_parts)
      throw CommandError{kExitInvalidInput,
                         gm::io::file_message(path, name + ".src: part " + std::to_string(s) +
                                                        " is out of range (the source has " +
                                                        std::to_string(source_parts) + ")")};
    if (t >= target_parts)
      throw CommandError{kExitInvalidInput,
                         gm::io::file_message(path, name + ".dst: part " + std::to_string(t) +
                                                        " is out of range (the target has " +
                                                        std::to_string(target_parts) + ")")};
    if (!sources.insert(s).second || !targets.insert(t).second)
      throw CommandError{kExitInvalidInput, gm::io::file_message(path, name + ": a part is paired twice")};
  }
  return file;
}

/// A landmark vertex pair routed to its parts: the part holding each vertex (the first, for a
/// vertex two parts share) and the vertex's number in it.
struct RoutedLandmark {
  gm::Index source_part = 0, target_part = 0;
  gm::LandmarkPair local;
  bool on_silhouette = false;
};

gm::Index part_holding(const FileParts& file, gm::Index vertex, gm::Index& local) {
  for (gm::Index p = 0; p < file.part_vertices.size(); ++p) {
    const auto& list = file.part_vertices[p];
    const auto it = std::lower_bound(list.begin(), list.end(), vertex);
    if (it != list.end() && *it == vertex) {
      local = gm::Index(it - list.begin());
      return p;
    }
  }
  return gm::kInvalid;
}

/// The worst of several reports' quality figures, key by key: the largest number (null, an
/// infinite energy, is the largest), face counts summed.
nlohmann::json worst_quality(const std::vector<nlohmann::json>& qualities) {
  if (qualities.empty()) return nlohmann::json::object();
  std::function<nlohmann::json(const std::vector<const nlohmann::json*>&, const std::string&)> merge =
      [&](const std::vector<const nlohmann::json*>& values, const std::string& key) -> nlohmann::json {
    const nlohmann::json& first = *values.front();
    if (first.is_object()) {
      nlohmann::json out = nlohmann::json::object();
      for (const auto& item : first.items()) {
        std::vector<const nlohmann::json*> children;
        for (const nlohmann::json* v : values)
          if (v->contains(item.key())) children.push_back(&(*v)[item.key()]);
        out[item.key()] = merge(children, item.key());
      }
      return out;
    }
    const bool counted = key == "faces" || key == "degenerate_faces";
    double total = 0, largest = -INFINITY;
    for (const nlohmann::json* v : values) {
      if (v->is_null()) return nullptr;
      if (!v->is_number()) return first;
      total += v->get<double>();
      largest = std::max(largest, v->get<double>());
    }
    if (counted) return std::uintmax_t(total);
    return largest;
  };
  std::vector<const nlohmann::json*> all;
  for (const nlohmann::json& q : qualities) all.push_back(&q);
  return merge(all, "");
}

nlohmann::json point_json(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

/// Genera add up; -1 (not a closed manifold surface) stays -1.
int add_genus(int sum, int genus) { return sum < 0 || genus < 0 ? -1 : sum + genus; }

/// One figure of every pair's report (`pairs`: the report's parts.pairs), summed or the largest.
template <class T>
T sum_over(const nlohmann::json& pairs, const char* group, const char* key) {
  T total{};
  for (const auto& p : pairs) total += p["report"][group][key].get<T>();
  return total;
}
template <class T>
T largest_over(const nlohmann::json& pairs, const char* group, const char* key) {
  T largest{};
  for (const auto& p : pairs) largest = std::max(largest, p["report"][group][key].get<T>());
  return largest;
}
bool all_over(const nlohmann::json& pairs, const char* group, const char* key) {
  return std::all_of(pairs.begin(), pairs.end(),
                     [&](const nlohmann::json& p) { return p["report"][group][key].get<bool>(); });
}

/// A part's share of its file's per-corner attributes (its faces, in order), with the file's
/// material.
gm::SurfaceAttributes part_attributes(const gm::SurfaceAttributes& file,
                                      const std::vector<gm::Index>& faces) {
  gm::SurfaceAttributes out;
  out.has_material = file.has_material;
  out.material = file.material;
  out.materials_dropped = file.materials_dropped;
  auto slice = [&](const std::vector<double>& from, std::vector<double>& to, std::size_t per_face) {
    if (from.empty()) return;
    for (const gm::Index f : faces)
      to.insert(to.end(), from.begin() + per_face * f, from.begin() + per_face * (f + 1));
  };
  slice(file.corner_positions, out.corner_positions, 9);
  slice(file.uv[0], out.uv[0], 6);
  slice(file.uv[1], out.uv[1], 6);
  slice(file.color, out.color, 12);
  return out;
}

}  // namespace

nlohmann::json run_parts_morph_job(const MorphJob& job, gm::SubdivisionScheme scheme,
                                   const Progress& progress, gm::io::ImportedMesh source_file,
                                   gm::io::ImportedMesh target_file,
                                   std::chrono::steady_clock::time_point job_start) {
  // Attributes are per face corner of the file; a reader whose attribute faces are not the mesh's
  // one to one gives none to carry.
  const bool dropped_attributes =
      (!source_file.attributes.empty() &&
       source_file.attributes.num_faces() != source_file.mesh.num_faces()) ||
      (!target_file.attributes.empty() && target_file.attributes.num_faces() != target_file.mesh.num_faces());
  if (dropped_attributes) source_file.attributes = target_file.attributes = {};
  const FileParts source = split_file(job.source, source_file);
  FileParts target = split_file(job.target, target_file);
  const std::optional<gm::io::LandmarkFile> landmark_file =
      read_part_landmarks(job.landmarks, source.parts.size(), target.parts.size());
  std::optional<std::vector<std::pair<gm::Index, gm::Index>>> explicit_pairs;
  if (landmark_file) explicit_pairs = landmark_file->parts;
  // Landmark vertices, named in the whole files, routed to their parts; they pair their parts.
  std::vector<RoutedLandmark> routed;
  std::vector<std::pair<gm::Index, gm::Index>> implied;
  if (landmark_file && !landmark_file->vertices.empty()) {
    std::vector<gm::LandmarkPair> pairs;
    try {
      pairs = gm::io::resolve_landmarks(*landmark_file, source_file.mesh, target_file.mesh);
    } catch (const gm::IoError& e) {
      throw CommandError{kExitInvalidInput, e.what()};
    }
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      RoutedLandmark r;
      r.on_silhouette = landmark_file->on_silhouette[k] != 0;
      r.source_part = part_holding(source, pairs[k].source, r.local.source);
      r.target_part = part_holding(target, pairs[k].target, r.local.target);
      const std::string name = "vertices[" + std::to_string(k) + "]";
      auto refuse = [&](const std::string& why) {
        throw CommandError{kExitInvalidInput, gm::io::file_message(job.landmarks, name + ": " + why)};
      };
      if (r.source_part == gm::kInvalid || r.target_part == gm::kInvalid) refuse("a vertex no face uses");
      auto on_small_part = [&](const FileParts& file, gm::Index part, const char* role) {
        if (!file.unmappable[part].empty())
          refuse(std::string("on the ") + role + "'s part " + std::to_string(part) + ", which is " +
                 file.unmappable[part]);
      };
      on_small_part(source, r.source_part, "source");
      on_small_part(target, r.target_part, "target");
      const std::pair<gm::Index, gm::Index> parts{r.source_part, r.target_part};
      if (explicit_pairs) {
        if (std::find(explicit_pairs->begin(), explicit_pairs->end(), parts) == explicit_pairs->end())
          refuse("joins the source's part " + std::to_string(r.source_part) + " and the target's part " +
                 std::to_string(r.target_part) + ", which \"parts\" does not pair");
      } else if (std::find(implied.begin(), implied.end(), parts) == implied.end()) {
        for (const auto& [s, t] : implied)
          if (s == parts.first || t == parts.second)
            refuse("pairs the source's part " + std::to_string(parts.first) + " with the target's part " +
                   std::to_string(parts.second) + ", where an earlier landmark paired part " +
                   std::to_string(s) + " with part " + std::to_string(t));
        implied.push_back(parts);
      }
      routed.push_back(r);
    }
  }
  gm::CrossParameterizationOptions options = pair_options(job.src_up, job.src_view, job.dst_up, job.dst_view);
  const PairAlignment aligned = align_pair(job.align, source_file.mesh, target_file.mesh,
                                           !job.dst_up.empty() || !job.dst_view.empty(), options);
  if (job.morph_space == "aligned") {
    gm::apply_alignment(*aligned.alignment, target_file.mesh);
    for (gm::Mesh& part : target.parts) {
      gm::apply_alignment(*aligned.alignment, part);
      part.build_corner_table();
    }
  }
  // Parts too small to map take no part in the pairing; a landmark file may not name them.
  // Parts the landmark vertices pair are paired so; the others by size and position.
  auto implied_source = [&](gm::Index i) {
    return std::any_of(implied.begin(), implied.end(), [&](const auto& p) { return p.first == i; });
  };
  auto implied_target = [&](gm::Index i) {
    return std::any_of(implied.begin(), implied.end(), [&](const auto& p) { return p.second == i; });
  };
  std::vector<gm::Index> source_ids, target_ids;
  for (gm::Index i = 0; i < source.parts.size(); ++i)
    if (source.unmappable[i].empty() && !implied_source(i)) source_ids.push_back(i);
  for (gm::Index i = 0; i < target.parts.size(); ++i)
    if (target.unmappable[i].empty() && !implied_target(i)) target_ids.push_back(i);
  std::vector<const gm::Mesh*> source_parts, target_parts;
  for (const gm::Index i : source_ids) source_parts.push_back(&source.parts[i]);
  for (const gm::Index i : target_ids) target_parts.push_back(&target.parts[i]);
  std::optional<std::vector<std::pair<gm::Index, gm::Index>>> named;
  if (explicit_pairs) {
    named.emplace();
    auto check = [&](const FileParts& file, gm::Index id, const char* role) {
      if (!file.unmappable[id].empty())
        throw CommandError{
            kExitInvalidInput,
            gm::io::file_message(job.landmarks, std::string("parts: the ") + role + "'s part " +
                                                    std::to_string(id) + " is " + file.unmappable[id])};
    };
    for (const auto& [s, t] : *explicit_pairs) {
      check(source, s, "source");
      check(target, t, "target");
      named->emplace_back(
          gm::Index(std::lower_bound(source_ids.begin(), source_ids.end(), s) - source_ids.begin()),
          gm::Index(std::lower_bound(target_ids.begin(), target_ids.end(), t) - target_ids.begin()));
    }
  }
  gm::PartPairing pairing =
      gm::pair_parts(gm::part_shapes(source_parts), gm::part_shapes(target_parts), named);
  // Back to the files' part numbers; the parts too small to map are left unpaired.
  for (gm::PartPair& pair : pairing.pairs) {
    pair.source = source_ids[pair.source];
    pair.target = target_ids[pair.target];
  }
  auto unpaired = [](std::vector<gm::Index>& list, const std::vector<gm::Index>& ids, const FileParts& file) {
    for (gm::Index& p : list) p = ids[p];
    for (gm::Index i = 0; i < file.parts.size(); ++i)
      if (!file.unmappable[i].empty()) list.push_back(i);
    std::sort(list.begin(), list.end());
  };
  unpaired(pairing.unpaired_source, source_ids, source);
  unpaired(pairing.unpaired_target, target_ids, target);
  for (const auto& [s, t] : implied) pairing.pairs.push_back({s, t, false, 0});
  std::sort(pairing.pairs.begin(), pairing.pairs.end(),
            [](const gm::PartPair& a, const gm::PartPair& b) { return a.source < b.source; });

  gm::MorphOptions morph_options;
  morph_options.frames = job.frames;
  morph_options.implicit.time_scale = job.time_scale;
  std::vector<gm::io::MorphAnimation> animations;
  std::vector<nlohmann::json> qualities;
  nlohmann::json report;
  report["parts"] = {{"pairs", nlohmann::json::array()},
                     {"unpaired_source", nlohmann::json::array()},
                     {"unpaired_target", nlohmann::json::array()}};
  nlohmann::json& pair_reports = report["parts"]["pairs"];
  nlohmann::json failed = nlohmann::json::array();
  double attribute_seconds = 0;
  nlohmann::json limits;
  for (std::size_t i = 0; i < pairing.pairs.size(); ++i) {
    const gm::PartPair& pair = pairing.pairs[i];
    progress.stage(int(10 + 60 * i / pairing.pairs.size()), "map and morph parts");
    const gm::Mesh& s = source.parts[pair.source];
    const gm::Mesh& t = target.parts[pair.target];
    gm::CrossParameterizationOptions pair_options = options;
    for (const RoutedLandmark& r : routed)
      if (r.source_part == pair.source && r.target_part == pair.target)
        (r.on_silhouette ? pair_options.silhouette_landmarks : pair_options.landmarks).push_back(r.local);
    if (landmark_file && landmark_file->holes) pair_options.holes = landmark_file->holes;  // "holes": []
    const gm::CrossParameterization map =
        cross_parameterize_files(s, t, pair_options, job.source, job.target, job.landmarks);
    const gm::Morph morph = gm::build_morph(map, morph_options);
    InputAttributes inputs;
    inputs.source = part_attributes(source_file.attributes, source.faces[pair.source]);
    inputs.target = part_attributes(target_file.attributes, target.faces[pair.target]);
    if (inputs.any()) {
      inputs.carry(map.metamesh);
      attribute_seconds += inputs.seconds;
    }
    animations.push_back(gm::io::morph_animation(morph, map.metamesh, job.duration, "morph",
                                                 &inputs.on_metamesh, inputs.target_charts.get()));
    const auto check_start = std::chrono::steady_clock::now();
    gm::MorphChecks checks;
    gm::CompositeDistortion composite;
    tbb::parallel_invoke([&] { checks = gm::check_morph(morph, map.metamesh, s, t); },
                         [&] { composite = gm::composite_distortion(map.metamesh); });
    const double checked = seconds_since(check_start);
    nlohmann::json r = morph_report(job.source, job.target, map, morph, checks, composite, job.out, 0,
                                    job.duration, 0, checked);
    r.erase("output");
    const std::string name = "part " + std::to_string(pair.source) + " -> " + std::to_string(pair.target);
    for (const auto& f : r["checks"]["failed"]) failed.push_back(name + ": " + f.get<std::string>());
    limits = r["checks"]["limits"];
    qualities.push_back(r["quality"]);
    pair_reports.push_back({{"src", pair.source},
                            {"dst", pair.target},
                            {"automatic", pair.automatic},
                            {"cost", pair.cost},
                            {"report", r}});
  }
  // Parts without a partner: the point of the other file's surface nearest the part's centroid.
  const gm::TriangleTree3 source_tree(source_file.mesh), target_tree(target_file.mesh);
  int start_genus = 0, end_genus = 0;
  for (const auto& p : pair_reports) {
    start_genus = add_genus(start_genus, p["report"]["checks"]["start_genus"].get<int>());
    end_genus = add_genus(end_genus, p["report"]["checks"]["end_genus"].get<int>());
  }
  std::vector<gm::io::MorphPart> vanishing;
  // A part without a partner keeps its own values per corner and takes the other file's UV and
  // colour at its point (read in the other file's chart there).
  auto vanish = [&](const FileParts& own, const gm::SurfaceAttributes& own_values, gm::Index p,
                    const gm::SurfaceAttributes& other_values, const gm::SurfaceCharts* other_charts,
                    const gm::TriangleTree3& other_tree, bool grows, int& genus, nlohmann::json& list) {
    const Eigen::Vector3d point = other_tree.closest(gm::area_centroid(own.parts[p])).point;
    const gm::SurfaceAttributes part = part_attributes(own_values, own.faces[p]);
    gm::io::VanishingAttributes a;
    a.own_uv = part.uv[0];
    a.own_color = part.color;
    if (other_charts) {
      std::vector<double> values;
      other_charts->values(other_charts->chart_at(point), point, values);
      auto at = values.begin();
      if (other_values.has_uv(0)) a.other_uv.assign(at, at + 2), at += 2;
      if (other_values.has_color()) a.other_color.assign(at, at + 4);
    }
    vanishing.push_back(gm::io::vanishing_part(own.parts[p], point, grows, std::size_t(job.frames), a));
    genus = add_genus(genus, own.genus[p]);
    list.push_back({{"part", p},
                    {"genus", own.genus[p]},
                    {grows ? "from" : "to", point_json(point)},
                    {"reason", own.unmappable[p].empty() ? std::string("no partner") : own.unmappable[p]}});
  };
  // Each file's charts, once, where a part of the other file needs them.
  auto charts_of = [](const gm::SurfaceAttributes& a, bool needed) {
    return needed && (a.has_uv(0) || a.has_color()) ? std::make_unique<gm::SurfaceCharts>(a) : nullptr;
  };
  const auto target_charts = charts_of(target_file.attributes, !pairing.unpaired_source.empty());
  const auto source_charts = charts_of(source_file.attributes, !pairing.unpaired_target.empty());
  for (const gm::Index p : pairing.unpaired_source)
    vanish(source, source_file.attributes, p, target_file.attributes, target_charts.get(), target_tree, false,
           start_genus, report["parts"]["unpaired_source"]);
  for (const gm::Index p : pairing.unpaired_target)
    vanish(target, target_file.attributes, p, source_file.attributes, source_charts.get(), source_tree, true,
           end_genus, report["parts"]["unpaired_target"]);
  if (!vanishing.empty()) {
    // The times and weights every pair's animation has (all of them share the keyframes).
    gm::io::MorphAnimation shrinking;
    shrinking.name = "morph";
    for (int k = 0; k < job.frames; ++k) {
      const double s = double(k) / double(job.frames - 1);
      shrinking.times.push_back(s * job.duration);
      shrinking.weights.push_back(s);
    }
    if (!animations.empty()) {
      shrinking.times = animations.front().times;
      shrinking.weights = animations.front().weights;
    }
    shrinking.parts = std::move(vanishing);
    animations.push_back(std::move(shrinking));
  }

  progress.stage(75, "animated glTF");
  const auto export_start = std::chrono::steady_clock::now();
  gm::io::MorphAnimation animation = gm::io::merge_morph_animations(std::move(animations));
  InputAttributes files;
  files.source = std::move(source_file.attributes);
  files.target = std::move(target_file.attributes);
  files.seconds = attribute_seconds;
  animation.materials = files.materials(job.embed_textures);
  const bool keep = !job.preview.empty() || !job.frames_dir.empty();
  gm::io::MorphAnimation kept;
  if (keep) kept = animation;
  const std::size_t nodes = animation.parts.size() + (animation.fixed.triangles.empty() ? 0 : 1);
  const ExportFigures exported =
      write_animation_file(job, scheme, std::move(animation), progress, export_start);
  if (!job.frames_dir.empty()) write_animation_keyframes(job.frames_dir, kept);
  double preview_seconds = 0;
  if (!job.preview.empty()) {
    progress.stage(82, "preview");
    const auto start = std::chrono::steady_clock::now();
    write_animation_preview(job, kept, options.source_orientation, files.source, files.target);
    preview_seconds = seconds_since(start);
  }
  progress.done();

  auto input = [](const std::string& path, const FileParts& parts, const std::vector<gm::Index>& unpaired) {
    int genus = 0;
    for (const int g : parts.genus) genus = add_genus(genus, g);
    return nlohmann::json{{"file", path},
                          {"genus", genus},
                          {"vertices", parts.vertices},
                          {"parts", parts.parts.size()},
                          {"part_genus", parts.genus},
                          {"unpaired_parts", unpaired.size()}};
  };
  report["source"] = input(job.source, source, pairing.unpaired_source);
  report["target"] = input(job.target, target, pairing.unpaired_target);
  // Sums over the pairs (the largest where a sum means nothing: passes, rounds, distances).
  const nlohmann::json& pairs = pair_reports;
  report["metamesh"] = {{"vertices", sum_over<std::uintmax_t>(pairs, "metamesh", "vertices")},
                        {"faces", sum_over<std::uintmax_t>(pairs, "metamesh", "faces")},
                        {"refinement_passes", largest_over<int>(pairs, "metamesh", "refinement_passes")},
                        {"converged", all_over(pairs, "metamesh", "converged")},
                        {"flipped", sum_over<std::uintmax_t>(pairs, "metamesh", "flipped")}};
  report["implicit"] = {
      {"seed_constraints", sum_over<std::uintmax_t>(pairs, "implicit", "seed_constraints")},
      {"fitted_constraints", sum_over<std::uintmax_t>(pairs, "implicit", "fitted_constraints")},
      {"fit_rounds", largest_over<int>(pairs, "implicit", "fit_rounds")},
      {"sign_mismatches", sum_over<std::uintmax_t>(pairs, "implicit", "sign_mismatches")}};
  report["animation"] = {
      {"keyframes", job.frames},
      {"parts", nodes},
      {"duration", job.duration},
      {"fixed_faces", sum_over<std::uintmax_t>(pairs, "animation", "fixed_faces")},
      {"keyframe_triangles", sum_over<std::uintmax_t>(pairs, "animation", "keyframe_triangles")},
      {"subdivision", {{"level", job.subdiv}, {"scheme", gm::to_string(scheme)}}},
      {"glb_faces", exported.animation_faces}};
  // The worst part pair's figure, key by key.
  report["quality"] = worst_quality(qualities);
  report["checks"] = {{"start_genus", start_genus},
                      {"end_genus", end_genus},
                      {"start_holes", sum_over<int>(pairs, "checks", "start_holes")},
                      {"end_holes", sum_over<int>(pairs, "checks", "end_holes")},
                      {"start_hausdorff", largest_over<double>(pairs, "checks", "start_hausdorff")},
                      {"end_hausdorff", largest_over<double>(pairs, "checks", "end_hausdorff")},
                      {"nonmanifold_edges", sum_over<std::uintmax_t>(pairs, "checks", "nonmanifold_edges")},
                      {"start_ok", all_over(pairs, "checks", "start_ok")},
                      {"end_ok", all_over(pairs, "checks", "end_ok")},
                      {"failed", failed},
                      {"limits", limits.is_null() ? limits_json(gm::QualityLimits{}) : limits}};
  report["output"] = {{"file", job.out}, {"bytes", std::filesystem::file_size(job.out)}};
  if (job.quantize || !job.compress.empty()) {
    report["output"]["quantize"] = true;
    report["output"]["compress"] = job.compress.empty() ? "none" : job.compress;
    report["output"]["bytes_uncompressed"] = exported.file.bytes_uncompressed;
    report["output"]["max_position_error"] = exported.file.max_position_error;
  }
  if (files.any()) report["attributes"] = files.json();  // inputs without any: no key, as for one part
  if (dropped_attributes)
    report["attributes"] = {
        {"carried", false},
        {"reason", "the reader gave attributes for other faces than the mesh's: none carried"}};
  if (aligned.alignment) {
    report["alignment"] = alignment_json(aligned);
    report["alignment"]["morph_space"] = job.morph_space;
  }
  if (!job.preview.empty()) {
    report["preview"] = {{"file", job.preview}, {"bytes", std::filesystem::file_size(job.preview)}};
    report["seconds"]["preview"] = preview_seconds;
  }
  const double map_seconds = sum_over<double>(pairs, "seconds", "map"),
               fit_seconds = sum_over<double>(pairs, "seconds", "implicit_fit"),
               frame_seconds = sum_over<double>(pairs, "seconds", "keyframes");
  report["seconds"]["map"] = map_seconds;
  report["seconds"]["implicit_fit"] = fit_seconds;
  report["seconds"]["keyframes"] = frame_seconds;
  report["seconds"]["export"] = exported.export_seconds;
  report["seconds"]["subdivision"] = exported.subdivision_seconds;
  report["seconds"]["total"] =
      map_seconds + fit_seconds + frame_seconds + exported.export_seconds + exported.subdivision_seconds;
  report["seconds"]["checks"] = sum_over<double>(pairs, "seconds", "checks");
  report["seconds"]["command"] = seconds_since(job_start);
  return report;
}

void print_parts_morph_text(const nlohmann::json& j) {
  for (const char* role : {"source", "target"}) {
    const auto& m = j[role];
    std::printf("%-9s %s: %zu parts, genus %d in all, %zu vertices\n", role,
                m["file"].get<std::string>().c_str(), m["parts"].get<std::size_t>(), m["genus"].get<int>(),
                m["vertices"].get<std::size_t>());
  }
  print_alignment_text(j);
  for (const auto& p : j["parts"]["pairs"]) {
    const auto& r = p["report"];
    std::printf("part      %u -> %u%s: genus %d -> %d, metamesh %u vertices, end %.4f%% of the diagonal%s\n",
                p["src"].get<unsigned>(), p["dst"].get<unsigned>(),
                p["automatic"].get<bool>() ? " (paired by size and position)" : "",
                r["source"]["genus"].get<int>(), r["target"]["genus"].get<int>(),
                r["metamesh"]["vertices"].get<unsigned>(), 100 * r["checks"]["end_hausdorff"].get<double>(),
                r["checks"]["failed"].empty() ? "" : "  (CHECK FAILED)");
  }
  for (const auto& p : j["parts"]["unpaired_source"])
    std::printf("part      %u of the source shrinks to a point of the target (%s)\n",
                p["part"].get<unsigned>(), p["reason"].get<std::string>().c_str());
  for (const auto& p : j["parts"]["unpaired_target"])
    std::printf("part      %u of the target grows from a point of the source (%s)\n",
                p["part"].get<unsigned>(), p["reason"].get<std::string>().c_str());
  const auto& c = j["checks"];
  std::printf("start     genus %d in all, %.2e of the source's diagonal from it%s\n",
              c["start_genus"].get<int>(), c["start_hausdorff"].get<double>(),
              c["start_ok"].get<bool>() ? "" : "  (CHECK FAILED)");
  std::printf("end       genus %d in all, %.4f%% of the target's diagonal from it%s\n",
              c["end_genus"].get<int>(), 100 * c["end_hausdorff"].get<double>(),
              c["end_ok"].get<bool>() ? "" : "  (CHECK FAILED)");
  print_quality_text(j["quality"]);
  if (j.contains("attributes") && j["attributes"].contains("reason"))
    std::printf("note      %s\n", j["attributes"]["reason"].get<std::string>().c_str());
  std::printf("wrote     %s (%ju bytes)\n", j["output"]["file"].get<std::string>().c_str(),
              j["output"]["bytes"].get<std::uintmax_t>());
  print_seconds_text(j["seconds"]);
}

}  // namespace genusmap::cli
