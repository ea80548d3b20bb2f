#include "subdivision.h"

#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <mutex>
#include <string>

#include "errors.h"

namespace genusmap {

namespace osd = OpenSubdiv::OPENSUBDIV_VERSION;

struct Subdivision::Refiner {
  std::unique_ptr<osd::Far::TopologyRefiner> refiner;
};

namespace {

// OpenSubdiv reports topology errors through one process-wide callback; the message is kept per
// thread so that refinements running in parallel (batch lanes, morph parts) do not mix them.
thread_local std::string osd_message;

void keep_osd_message(osd::Far::ErrorType, const char* message) {
  if (osd_message.empty()) osd_message = message ? message : "unknown error";
}

void install_osd_callbacks() {
  static std::once_flag once;
  std::call_once(once, [] {
    osd::Far::SetErrorCallback(keep_osd_message);
    osd::Far::SetWarningCallback([](const char*) {});  // warnings are not errors; say nothing
  });
}

/// Vertices on an edge used by exactly one triangle (the open boundary), ascending.
std::vector<int> boundary_vertices(std::span<const Index> triangles) {
  std::vector<std::pair<Index, Index>> edges;
  edges.reserve(triangles.size());
  for (std::size_t c = 0; c < triangles.size(); ++c) {
    const Index a = triangles[c], b = triangles[c % 3 == 2 ? c - 2 : c + 1];
    edges.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(edges.begin(), edges.end());
  std::vector<int> out;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) out.insert(out.end(), {int(edges[i].first), int(edges[i].second)});
    i = j;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

/// One vertex's values inside a flat array, as Far::PrimvarRefiner wants a vertex: Clear() and
/// AddWithWeight().
struct Row {
  double* x;
  int width;
  void Clear() { std::fill(x, x + width, 0.0); }
  void AddWithWeight(const Row& source, double weight) {
    for (int c = 0; c < width; ++c) x[c] += weight * source.x[c];
  }
};
struct Rows {
  double* first;
  int width;
  Row operator[](int i) const { return {first + std::size_t(i) * std::size_t(width), width}; }
};

/// The refused inputs of build_subdivision, each with its InvalidInput.
void check_subdivision_input(std::span<const Index> triangles, Index vertex_count,
                             const SubdivisionOptions& options) {
  const int level = options.level;
  if (level < 1 || level > kMaxSubdivisionLevel)
    throw InvalidInput("subdivision level " + std::to_string(level) + " is out of range (1.." +
                       std::to_string(kMaxSubdivisionLevel) + ")");
  if (triangles.empty() || triangles.size() % 3 != 0)
    throw InvalidInput("subdivision: no triangles, or an index count that is not a multiple of 3");
  if (vertex_count > Index(std::numeric_limits<int>::max()))
    throw InvalidInput("subdivision: too many vertices for OpenSubdiv");
  std::vector<char> used(vertex_count, 0);
  for (Index v : triangles) {
    if (v >= vertex_count)
      throw InvalidInput("subdivision: vertex index " + std::to_string(v) + " is out of range (" +
                         std::to_string(vertex_count) + " vertices)");
    used[v] = 1;
  }
  if (std::find(used.begin(), used.end(), 0) != used.end())
    throw InvalidInput("subdivision: a vertex is used by no triangle");
  const bool quads = options.scheme != SubdivisionScheme::loop;
  // Refined triangle count: 4^N per triangle (Loop), or 3 * 4^(N-1) quads of two triangles each.
  const double growth = quads ? 6.0 * double(1ull << (2 * (level - 1))) : double(1ull << (2 * level));
  if (double(triangles.size()) * growth >= double(std::numeric_limits<Index>::max()))
    throw InvalidInput("subdivision level " + std::to_string(level) + " of " +
                       std::to_string(triangles.size() / 3) + " triangles would not fit 32-bit indices");
}

/// The refused face-varying channels of build_subdivision, each with its InvalidInput.
void check_channels(std::span<const Index> triangles, std::span<const FaceVaryingChannel> channels) {
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const FaceVaryingChannel& channel = channels[c];
    const std::string name = "subdivision: face-varying channel " + std::to_string(c);
    if (channel.corner_values.size() != triangles.size())
      throw InvalidInput(name + " has " + std::to_string(channel.corner_values.size()) + " corners for " +
                         std::to_string(triangles.size()));
    if (channel.values > Index(std::numeric_limits<int>::max()))
      throw InvalidInput(name + " has too many values for OpenSubdiv");
    // Each value's vertex: OpenSubdiv takes a value shared by two vertices as broken topology.
    std::vector<Index> vertex_of(channel.values, kInvalid);
    for (std::size_t k = 0; k < triangles.size(); ++k) {
      const Index value = channel.corner_values[k];
      if (value >= channel.values)
        throw InvalidInput(name + ": value " + std::to_string(value) + " is out of range (" +
                           std::to_string(channel.values) + " values)");
      if (vertex_of[value] == kInvalid) vertex_of[value] = triangles[k];
      if (vertex_of[value] != triangles[k])
        throw InvalidInput(name + ": value " + std::to_string(value) + " is used by two vertices");
    }
    if (std::find(vertex_of.begin(), vertex_of.end(), kInvalid) != vertex_of.end())
      throw InvalidInput(name + ": a value is used by no corner");
  }
}

/// OpenSubdiv's topology of the triangles, refined uniformly to options.level; the open boundary's
/// vertices are infinitely sharp corners when options.pin_boundary.
/// \throw InvalidInput with OpenSubdiv's message when it rejects the topology.
std::unique_ptr<osd::Far::TopologyRefiner> refine_topology(std::span<const Index> triangles,
                                                           Index vertex_count,
                                                           const SubdivisionOptions& options,
                                                           std::span<const FaceVaryingChannel> channels) {
  using Descriptor = osd::Far::TopologyDescriptor;
  using Factory = osd::Far::TopologyRefinerFactory<Descriptor>;
  install_osd_callbacks();
  osd_message.clear();
  osd::Sdc::Options sdc;
  sdc.SetVtxBoundaryInterpolation(osd::Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
  const osd::Sdc::SchemeType type = options.scheme == SubdivisionScheme::loop ? osd::Sdc::SCHEME_LOOP
                                    : options.scheme == SubdivisionScheme::catmark
                                        ? osd::Sdc::SCHEME_CATMARK
                                        : osd::Sdc::SCHEME_BILINEAR;
  const std::size_t faces = triangles.size() / 3;
  std::vector<int> per_face(faces, 3);
  std::vector<int> indices(triangles.begin(), triangles.end());
  std::vector<int> corners;
  std::vector<float> sharpness;
  if (options.pin_boundary) {
    corners = boundary_vertices(triangles);
    sharpness.assign(corners.size(), osd::Sdc::Crease::SHARPNESS_INFINITE);
  }
  Descriptor descriptor;
  descriptor.numVertices = int(vertex_count);
  descriptor.numFaces = int(faces);
  descriptor.numVertsPerFace = per_face.data();
  descriptor.vertIndicesPerFace = indices.data();
  descriptor.numCorners = int(corners.size());
  descriptor.cornerVertexIndices = corners.data();
  descriptor.cornerWeights = sharpness.data();
  std::vector<std::vector<int>> fvar_indices;
  fvar_indices.reserve(channels.size());
  std::vector<Descriptor::FVarChannel> fvar(channels.size());
  if (!channels.empty()) {
    sdc.SetFVarLinearInterpolation(options.face_varying == SubdivisionOptions::FaceVarying::linear_all
                                       ? osd::Sdc::Options::FVAR_LINEAR_ALL
                                       : osd::Sdc::Options::FVAR_LINEAR_BOUNDARIES);
    for (std::size_t c = 0; c < channels.size(); ++c) {
      fvar_indices.emplace_back(channels[c].corner_values.begin(), channels[c].corner_values.end());
      fvar[c].numValues = int(channels[c].values);
      fvar[c].valueIndices = fvar_indices.back().data();
    }
    descriptor.numFVarChannels = int(fvar.size());
    descriptor.fvarChannels = fvar.data();
  }

  std::unique_ptr<osd::Far::TopologyRefiner> refiner(
      Factory::Create(descriptor, Factory::Options(type, sdc)));
  if (!refiner) throw InvalidInput("subdivision: OpenSubdiv rejects the topology: " + osd_message);
  refiner->RefineUniform(osd::Far::TopologyRefiner::UniformOptions(options.level));
  if (!osd_message.empty()) throw InvalidInput("subdivision: OpenSubdiv: " + osd_message);
  return refiner;
}

/// The refined level's faces as triangles: triangles as they are, quads split along 0-2. With a
/// channel >= 0, the corners' values in that face-varying channel instead of their vertices.
std::vector<Index> refined_triangles(const osd::Far::TopologyLevel& last, bool quads, int channel = -1) {
  std::vector<Index> triangles;
  const int refined_faces = last.GetNumFaces();
  triangles.reserve(std::size_t(refined_faces) * (quads ? 6 : 3));
  for (int f = 0; f < refined_faces; ++f) {
    const osd::Far::ConstIndexArray v =
        channel < 0 ? last.GetFaceVertices(f) : last.GetFaceFVarValues(f, channel);
    if (v.size() == 3) {
      triangles.insert(triangles.end(), {Index(v[0]), Index(v[1]), Index(v[2])});
    } else if (v.size() == 4) {
      // Always along 0-2: the same split for every vertex array refined through it.
      triangles.insert(triangles.end(),
                       {Index(v[0]), Index(v[1]), Index(v[2]), Index(v[0]), Index(v[2]), Index(v[3])});
    } else {
      throw InvalidInput("subdivision: OpenSubdiv gave a face with " + std::to_string(v.size()) +
                         " vertices");
    }
  }
  return triangles;
}

}  // namespace

SubdivisionScheme subdivision_scheme(std::string_view name) {
  if (name == "loop") return SubdivisionScheme::loop;
  if (name == "catmark") return SubdivisionScheme::catmark;
  if (name == "bilinear") return SubdivisionScheme::bilinear;
  throw InvalidInput("unknown subdivision scheme '" + std::string(name) + "' (loop, catmark or bilinear)");
}

const char* to_string(SubdivisionScheme scheme) {
  switch (scheme) {
    case SubdivisionScheme::loop:
      return "loop";
    case SubdivisionScheme::catmark:
      return "catmark";
    case SubdivisionScheme::bilinear:
      return "bilinear";
  }
  return "loop";
}

std::vector<double> Subdivision::apply(std::span<const double> values, int width) const {
  if (width <= 0 || values.size() != std::size_t(input_vertices_) * std::size_t(width))
    throw InvalidInput("subdivision: " + std::to_string(values.size()) + " values for " +
                       std::to_string(input_vertices_) + " vertices of width " + std::to_string(width));
  const osd::Far::TopologyRefiner& refiner = *refiner_->refiner;
  const std::size_t w = std::size_t(width);
  // Level by level in one buffer: level l's vertices follow level l-1's.
  std::vector<double> levels(std::size_t(refiner.GetNumVerticesTotal()) * w);
  std::copy(values.begin(), values.end(), levels.begin());
  const osd::Far::PrimvarRefinerReal<double> primvars(refiner);
  std::size_t offset = 0;
  for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
    const std::size_t next = offset + std::size_t(refiner.GetLevel(level - 1).GetNumVertices()) * w;
    const Rows source{levels.data() + offset, width};
    Rows target{levels.data() + next, width};
    primvars.Interpolate(level, source, target);
    offset = next;
  }
  return std::vector<double>(levels.begin() + std::ptrdiff_t(offset), levels.end());
}

std::vector<double> Subdivision::apply_face_varying(int channel, std::span<const double> values,
                                                    int width) const {
  if (channel < 0 || channel >= face_varying_channels())
    throw InvalidInput("subdivision: no face-varying channel " + std::to_string(channel));
  const Index input = input_values_[std::size_t(channel)];
  if (width <= 0 || values.size() != std::size_t(input) * std::size_t(width))
    throw InvalidInput("subdivision: " + std::to_string(values.size()) + " values for " +
                       std::to_string(input) + " face-varying values of width " + std::to_string(width));
  const osd::Far::TopologyRefiner& refiner = *refiner_->refiner;
  const std::size_t w = std::size_t(width);
  // Level by level in one buffer, as apply().
  std::vector<double> levels(std::size_t(refiner.GetNumFVarValuesTotal(channel)) * w);
  std::copy(values.begin(), values.end(), levels.begin());
  const osd::Far::PrimvarRefinerReal<double> primvars(refiner);
  std::size_t offset = 0;
  for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
    const std::size_t next = offset + std::size_t(refiner.GetLevel(level - 1).GetNumFVarValues(channel)) * w;
    const Rows source{levels.data() + offset, width};
    Rows target{levels.data() + next, width};
    primvars.InterpolateFaceVarying(level, source, target, channel);
    offset = next;
  }
  return std::vector<double>(levels.begin() + std::ptrdiff_t(offset), levels.end());
}

Subdivision build_subdivision(std::span<const Index> triangles, Index vertex_count,
                              const SubdivisionOptions& options,
                              std::span<const FaceVaryingChannel> channels) {
  check_subdivision_input(triangles, vertex_count, options);
  check_channels(triangles, channels);
  std::unique_ptr<osd::Far::TopologyRefiner> refiner =
      refine_topology(triangles, vertex_count, options, channels);
  Subdivision out;
  out.input_vertices_ = vertex_count;
  const osd::Far::TopologyLevel& last = refiner->GetLevel(options.level);
  out.output_vertices_ = Index(last.GetNumVertices());
  const bool quads = options.scheme != SubdivisionScheme::loop;
  out.triangles_ = refined_triangles(last, quads);
  for (int c = 0; c < int(channels.size()); ++c) {
    out.input_values_.push_back(channels[std::size_t(c)].values);
    out.channel_values_.push_back(Index(last.GetNumFVarValues(c)));
    out.channel_corners_.push_back(refined_triangles(last, quads, c));
  }
  out.refiner_ = std::make_shared<const Subdivision::Refiner>(Subdivision::Refiner{std::move(refiner)});
  return out;
}

Mesh subdivide(const Mesh& mesh, const SubdivisionOptions& options) {
  const Subdivision s = build_subdivision(mesh.triangles(), mesh.num_vertices(), options);
  std::vector<double> positions(3 * std::size_t(mesh.num_vertices()));
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    positions[3 * v] = mesh.x()[v];
    positions[3 * v + 1] = mesh.y()[v];
    positions[3 * v + 2] = mesh.z()[v];
  }
  return Mesh(s.apply(positions), s.triangles());
}

}  // namespace genusmap
