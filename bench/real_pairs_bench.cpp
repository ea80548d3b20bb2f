// Real pairs, timed as a render farm pays for them: the `genusmap morph` command itself (the tool
// binary: import, map, keyframes, checks, GLB written) on the shared mesh pairs of the map-quality
// issue, on generated pairs of 10k and 100k faces each, and on a real pair refined to about 150k
// faces (`genusmap refine`), each in a process of its own. Per pair it prints the wall time, the
// seconds per 100k input faces (both meshes together; target <= 1 s on 2 threads), the peak memory
// of the process from wait4 (target <= 1 KiB per input face), the quality figures the tool reports
// (--json) and the same figures measured here, independently, from the GLB it wrote; and, in the
// same run, the OpenVDB level-set morph of the same pair (openvdb_peer_bench, a process of its own),
// with the ratio (target >= 8x). Benchmarks print figures and never fail on a slow or bad figure.
//
//   real_pairs_bench [--tool PATH] [--peer PATH] [--meshes DIR] [--threads N] [--frames N]
//                    [--peer-frames N] [--repeats R] [--only TEXT] [--no-peer] [--no-generated]
//                    [--no-refined] [--work DIR] [--json FILE]
//
// --threads: the tool's and the peer's (default 2); --frames: the tool's keyframes (default 30);
// --peer-frames: the peer's frames (default: --frames); --repeats: runs per pair, the fastest kept
// (default 1); --only: the pairs whose name contains TEXT; --work: where inputs and outputs are
// written and kept (default: a temporary folder, removed at the end). Pairs of ../shared/meshes
// (--meshes) are skipped with a message when the folder is absent.
//
// Measured here from the GLB (read back in float32, as an engine reads it), with exact
// point-to-triangle distances (TriangleTree3):
//   folded     share of the last keyframe's area whose face normal points against the normal of the
//              closest DST face, queried at the face centroid pushed 1e-6 DST diagonals along the
//              face's own normal (so a face on a thin part finds its own side of it);
//              "start folded": the same for keyframe 0 against SRC (must be 0)
//   slivers    share of the last keyframe's faces with a minimum angle under 1 degree (3-D)
//   cover      largest distance from DST's surface samples (vertices, face centroids, edge midpoints)
//              to the last keyframe, and from the last keyframe's samples to DST, over DST's diagonal
//   Dirichlet  composite symmetric Dirichlet energy of the faces whole throughout the morph (the
//              GLB's fixed part: its weight-0 and weight-1 positions), DST scaled to SRC's area;
//              area-weighted mean, 95th percentile, max (on a genus-0 pair: every metamesh face)
//   meta       metamesh vertices / max(V_src, V_dst), from the report
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <tbb/parallel_for.h>
#include <Eigen/Dense>

#include "bench_timing.h"
#include "geometry.h"
#include "gltf_morph_animation_reader.h"
#include "mesh_io.h"
#include "spatial_index.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace genusmap;

namespace {

struct Options {
  fs::path tool, peer, meshes, work, json_path;
  int threads = 2, frames = 30, peer_frames = 0, repeats = 1;
  std::string only;
  bool with_peer = true, generated = true, refined = true;
};

/// How an input file is made: taken as it is, `genusmap generate`d, or `genusmap refine`d.
struct InputSpec {
  std::string file;               ///< file name in the work folder, or the shared mesh's name
  std::vector<std::string> make;  ///< tool arguments that write it (empty: a shared mesh as given)
};

struct PairSpec {
  std::string name;
  InputSpec source, target;
  bool shared = false;  ///< reads ../shared/meshes (skipped without it)
};

/// What one child process did.
struct ProcessRun {
  int exit_code = -1;  ///< -1: killed by a signal or not started
  double wall_seconds = 0;
  double peak_rss_mib = 0;  ///< ru_maxrss from wait4: the process (and any helper it waited for)
};

/// Runs argv[0] with the arguments, standard output and error to `log`, and waits for it.
ProcessRun run_process(const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  ProcessRun run;
  const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (out < 0) return run;
  const auto start = bench::Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) ::dup2(null, 0);
    ::dup2(out, 1);
    ::dup2(out, 2);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(out);
  if (pid < 0) return run;
  int status = 0;
  rusage usage{};
  while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  run.wall_seconds = bench::seconds_since(start);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.peak_rss_mib = double(usage.ru_maxrss) / 1024.0;
  return run;
}

/// j at a dotted path ("checks.end_ok"), or nullptr.
const json* at_path(const json& j, const std::string& path) {
  const json* node = &j;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    const std::size_t end = std::min(path.find('.', begin), path.size());
    const std::string key = path.substr(begin, end - begin);
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
    begin = end + 1;
  }
  return node;
}

std::optional<double> number_at(const json& j, const std::string& path) {
  const json* v = at_path(j, path);
  if (v && v->is_number()) return v->get<double>();
  if (v && v->is_boolean()) return v->get<bool>() ? 1.0 : 0.0;
  return std::nullopt;
}

// ---- Figures measured here from the GLB ------------------------------------------------------------

/// Keyframe k of a morph GLB as a triangle soup (parts not welded to each other): the fixed part and
/// every part shown at k, at k's weight, rounded to float as a client computes it.
Mesh keyframe_surface(const io::MorphAnimation& animation, std::size_t k) {
  const double w = animation.weights[k];
  std::vector<double> positions;
  std::vector<Index> triangles;
  auto append = [&](const io::MorphPart& part) {
    const Index offset = Index(positions.size() / 3);
    for (std::size_t i = 0; i < part.base.size(); ++i)
      positions.push_back(double(float(part.base[i] + w * (part.target[i] - part.base[i]))));
    for (const Index v : part.triangles) triangles.push_back(offset + v);
  };
  append(animation.fixed);
  for (const io::MorphPart& part : animation.parts)
    if (part.first <= k && k <= part.last) append(part);
  return Mesh(positions, triangles);
}

struct Triangle {
  Eigen::Vector3d a, b, c;
  Eigen::Vector3d cross() const { return (b - a).cross(c - a); }
};

Triangle triangle(const Mesh& mesh, Index f) {
  return {mesh.position(mesh.vertex(3 * f)), mesh.position(mesh.vertex(3 * f + 1)),
          mesh.position(mesh.vertex(3 * f + 2))};
}

double surface_area(const Mesh& mesh) {
  double area = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f) area += 0.5 * triangle(mesh, f).cross().norm();
  return area;
}

/// Share of `frame`'s area whose normal points against the closest face of `reference` (see the
/// header: centroid pushed 1e-6 diagonals along the face's own normal).
double folded_area_share(const Mesh& frame, const Mesh& reference, const TriangleTree3& tree) {
  const double push = 1e-6 * bounding_box_diagonal(reference);
  std::vector<double> area(frame.num_faces(), 0.0), folded(frame.num_faces(), 0.0);
  tbb::parallel_for(Index(0), frame.num_faces(), [&](Index f) {
    const Triangle t = triangle(frame, f);
    const Eigen::Vector3d n = t.cross();
    const double length = n.norm();
    if (!(length > 0)) return;
    area[f] = 0.5 * length;
    const Eigen::Vector3d query = (t.a + t.b + t.c) / 3 + push * n / length;
    const TriangleTree3::Hit hit = tree.closest(query);
    if (hit.face == kInvalid) return;
    if (n.dot(triangle(reference, hit.face).cross()) < 0) folded[f] = area[f];
  });
  double total = 0, bad = 0;
  for (Index f = 0; f < frame.num_faces(); ++f) total += area[f], bad += folded[f];
  return total > 0 ? bad / total : 0;
}

/// Share of faces whose smallest angle is under 1 degree (a face of zero area counts).
double sliver_share(const Mesh& frame) {
  if (frame.num_faces() == 0) return 0;
  const double limit = std::numbers::pi / 180;
  std::vector<char> sliver(frame.num_faces(), 0);
  tbb::parallel_for(Index(0), frame.num_faces(), [&](Index f) {
    const Triangle t = triangle(frame, f);
    const Eigen::Vector3d p[3] = {t.a, t.b, t.c};
    double smallest = std::numbers::pi;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d u = p[(i + 1) % 3] - p[i], v = p[(i + 2) % 3] - p[i];
      smallest = std::min(smallest, std::atan2(u.cross(v).norm(), u.dot(v)));
    }
    sliver[f] = !(smallest >= limit);
  });
  std::size_t count = 0;
  for (const char s : sliver) count += s;
  return double(count) / frame.num_faces();
}

struct DirichletFigures {
  double mean = 0, p95 = 0, max = 0;  ///< mean over the faces of finite energy; max infinite when any is not
  std::size_t faces = 0;
  std::size_t degenerate = 0;  ///< faces of zero area at either end (in float, as stored): infinite energy
};

/// Symmetric Dirichlet energy of the map from each face at weight 0 to the same face at weight 1
/// (each in its own plane), the weight-1 shape scaled by sqrt(scale_area); area-weighted at weight 0.
/// A face of zero area at either end has infinite energy: counted apart, not in the mean.
DirichletFigures composite_dirichlet(const io::MorphPart& part, double scale_area) {
  const std::size_t faces = part.triangles.size() / 3;
  std::vector<double> energy(faces, 0.0), weight(faces, 0.0);
  const double scale = std::sqrt(scale_area);
  auto corner = [&](const std::vector<double>& p, std::size_t f, int c) {
    const std::size_t v = part.triangles[3 * f + std::size_t(c)];
    return Eigen::Vector3d(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
  };
  // The triangle's edges b - a and c - a in an orthonormal frame of its own plane.
  auto planar = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const Eigen::Vector3d e1 = b - a, e2 = c - a;
    Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
    const double l1 = e1.norm();
    if (!(l1 > 0)) return m;
    const Eigen::Vector3d x = e1 / l1;
    const Eigen::Vector3d y = (e2 - e2.dot(x) * x);
    m(0, 0) = l1;
    m(0, 1) = e2.dot(x);
    m(1, 1) = y.norm();
    return m;
  };
  tbb::parallel_for(std::size_t(0), faces, [&](std::size_t f) {
    const Eigen::Matrix2d p0 =
        planar(corner(part.base, f, 0), corner(part.base, f, 1), corner(part.base, f, 2));
    const Eigen::Matrix2d p1 =
        scale * planar(corner(part.target, f, 0), corner(part.target, f, 1), corner(part.target, f, 2));
    weight[f] = 0.5 * std::abs(p0.determinant());
    if (!(std::abs(p0.determinant()) > 0) || !(std::abs(p1.determinant()) > 0)) {
      energy[f] = std::numeric_limits<double>::infinity();
      return;
    }
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(p1 * p0.inverse()).singularValues();
    energy[f] = s.squaredNorm() + 1 / (s[0] * s[0]) + 1 / (s[1] * s[1]);
  });
  DirichletFigures d;
  d.faces = faces;
  if (faces == 0) return d;
  std::vector<std::size_t> order(faces);
  for (std::size_t f = 0; f < faces; ++f) order[f] = f;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return energy[a] < energy[b]; });
  double total = 0, sum = 0;
  double finite_total = 0;
  for (std::size_t f = 0; f < faces; ++f) {
    total += weight[f];
    if (!std::isfinite(energy[f])) continue;
    finite_total += weight[f];
    sum += weight[f] * energy[f];
  }
  d.mean = finite_total > 0 ? sum / finite_total : 0;
  d.max = energy[order.back()];
  double running = 0;
  d.p95 = d.max;
  for (const std::size_t f : order) {
    running += weight[f];
    if (running >= 0.95 * total) {
      d.p95 = energy[f];
      break;
    }
  }
  for (std::size_t f = 0; f < faces; ++f) d.degenerate += !std::isfinite(energy[f]);
  return d;
}

struct Measured {
  double end_folded = 0, start_folded = 0, end_slivers = 0, start_slivers = 0;
  double cover_target_to_end = 0, cover_end_to_target = 0, start_distance = 0;
  DirichletFigures dirichlet;
  std::size_t end_faces = 0;
  double seconds = 0;
};

Measured measure_glb(const fs::path& glb, const Mesh& source, const Mesh& target) {
  const auto start = bench::Clock::now();
  const std::optional<io::MorphAnimation> animation = io::read_morph_animation_gltf(glb);
  if (!animation || animation->times.empty()) throw std::runtime_error(glb.string() + ": no morph animation");
  const Mesh first = keyframe_surface(*animation, 0),
             last = keyframe_surface(*animation, animation->times.size() - 1);
  const TriangleTree3 to_source(source), to_target(target), to_last(last), to_first(first);
  Measured m;
  m.end_faces = last.num_faces();
  m.end_folded = folded_area_share(last, target, to_target);
  m.start_folded = folded_area_share(first, source, to_source);
  m.end_slivers = sliver_share(last);
  m.start_slivers = sliver_share(first);
  const double diagonal = bounding_box_diagonal(target);
  m.cover_target_to_end = max_distance(surface_samples(target), to_last) / diagonal;
  m.cover_end_to_target = max_distance(surface_samples(last), to_target) / diagonal;
  m.start_distance = std::max(max_distance(surface_samples(first), to_source),
                              max_distance(surface_samples(source), to_first)) /
                     bounding_box_diagonal(source);
  m.dirichlet = composite_dirichlet(animation->fixed, surface_area(source) / surface_area(target));
  m.seconds = bench::seconds_since(start);
  return m;
}

// ---- The pairs ----------------------------------------------------------------------------------------

std::vector<PairSpec> pair_specs(const Options& o) {
  std::vector<PairSpec> pairs;
  const std::pair<const char*, const char*> shared[] = {
      {"spot.obj", "cow.off"},
      {"kitten-750v.obj", "bunny-3k.off"},
      {"fertility.off", "armadillo-14k.obj"},
      {"skull-5k.obj", "elephant.obj"},
      {"3holes.off", "fertility.off"},
      {"bunny-30k.obj", "kitten-750v.obj"},
      {"fish-945v.obj", "knight-502v.off"},
      {"torus-2304v.obj", "spot.obj"},
      // Open surfaces: holes closed by hole disks.
      {"bad/hand-open-boundary.obj", "spot.obj"},
      {"spot.obj", "bad/hand-open-boundary.obj"},
      {"bad/hand-open-boundary.obj", "fertility.off"},
      // Several parts: the teapot's body, lid, spout
      // and handle; the body paired, the rest shrink.
      {"bad/teapot-open-multicomponent.obj", "spot.obj"},
      {"bad/teapot-open-multicomponent.obj", "bad/hand-open-boundary.obj"}};
  auto stem = [](const std::string& file) { return fs::path(file).stem().string(); };
  for (const auto& [from, to] : shared)
    pairs.push_back({stem(from) + " -> " + stem(to), {from, {}}, {to, {}}, true});
  auto refine = [](const std::string& shared_file, const std::string& file) {
    return InputSpec{file, {"refine", "@" + shared_file, "--level", "1", "-o", file}};
  };
  // Open onto open: the hand onto its refined copy, the hole paired by position (kept open).
  pairs.push_back({"hand-open-boundary -> hand-6k (refine --level 1; hole paired)",
                   {"bad/hand-open-boundary.obj", {}},
                   refine("bad/hand-open-boundary.obj", "hand-6k.obj"),
                   true});
  if (o.generated)
    for (const unsigned faces : {10000u, 100000u}) {
      const std::string k = std::to_string(faces / 1000) + "k";
      auto generate = [&](int genus) {
        std::string file = "generated-g";
        file += std::to_string(genus);
        file += '-';
        file += k;
        file += ".obj";
        return InputSpec{
            file,
            {"generate", "--genus", std::to_string(genus), "--faces", std::to_string(faces), "-o", file}};
      };
      std::string name = "generated g3 -> g1, ";
      name += k;
      name += " + ";
      name += k;
      pairs.push_back({name, generate(3), generate(1), false});
      // An open plate: genus 2 with three holes, onto a closed genus-0 plate.
      InputSpec open = generate(2);
      open.file = "generated-g2-3holes-" + k + ".obj";
      open.make.back() = open.file;
      open.make.insert(open.make.end() - 2, {"--holes", "3"});
      pairs.push_back({"generated open g2 (3 holes) -> g0, " + k + " + " + k, open, generate(0), false});
      // Open onto open: the three holes of each, at the same places, paired by position.
      InputSpec open1 = generate(1);
      open1.file = "generated-g1-3holes-" + k + ".obj";
      open1.make.back() = open1.file;
      open1.make.insert(open1.make.end() - 2, {"--holes", "3"});
      pairs.push_back(
          {"generated open g2 (3 holes) -> open g1 (3 holes), " + k + " + " + k, open, open1, false});
      // Several parts: a plate and two spheres onto a plate and one sphere (paired by size and
      // position; the other sphere shrinks).
      InputSpec parts3 = generate(2), parts2 = generate(1);
      parts3.file = "generated-g2-3parts-" + k + ".obj";
      parts3.make.back() = parts3.file;
      parts3.make.insert(parts3.make.end() - 2, {"--parts", "3"});
      parts2.file = "generated-g1-2parts-" + k + ".obj";
      parts2.make.back() = parts2.file;
      parts2.make.insert(parts2.make.end() - 2, {"--parts", "2"});
      pairs.push_back({"generated g2 + 2 spheres -> g1 + 1 sphere, " + k + " + " + k, parts3, parts2, false});
    }
  if (o.refined) {
    // Loop refinement, one level: x4 faces; fertility -> armadillo as in the table, at 36k + 117k.
    pairs.push_back({"fertility-36k -> armadillo-117k (refine --level 1)",
                     refine("fertility.off", "fertility-36k.obj"),
                     refine("armadillo-14k.obj", "armadillo-117k.obj"), true});
  }
  return pairs;
}

struct PairResult {
  PairSpec spec;
  std::string status = "ok";
  fs::path source, target;
  Index source_faces = 0, target_faces = 0, source_vertices = 0, target_vertices = 0;
  ProcessRun run;  ///< the fastest of the repeats
  json report;     ///< the tool's --json report (null when none)
  std::optional<Measured> measured;
  std::string measure_error;
  std::optional<double> peer_seconds;
  ProcessRun peer_run;
  std::string peer_status;
  double input_faces() const { return double(source_faces) + double(target_faces); }
};

/// The input file, made first when it is generated or refined; "" when it cannot be had.
fs::path prepare_input(const InputSpec& input, const Options& o, std::string& error) {
  if (input.make.empty()) return o.meshes / input.file;
  fs::path file = o.work / input.file;
  if (fs::exists(file)) return file;
  std::vector<std::string> argv{o.tool.string()};
  for (const std::string& a : input.make)
    argv.push_back(a.starts_with("@") ? (o.meshes / a.substr(1)).string()
                   : a == input.file  ? file.string()
                                      : a);
  const ProcessRun made = run_process(argv, o.work / (input.file + ".log"));
  if (made.exit_code != 0) {
    error = "making " + input.file + " failed (exit " + std::to_string(made.exit_code) + ", see " +
            (o.work / (input.file + ".log")).string() + ")";
    return {};
  }
  return file;
}

std::string slug(const std::string& name) {
  std::string s;
  for (const char c : name) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return s.substr(0, 60);
}

PairResult run_pair(const PairSpec& spec, const Options& o) {
  PairResult r;
  r.spec = spec;
  std::string error;
  r.source = prepare_input(spec.source, o, error);
  if (!r.source.empty()) r.target = prepare_input(spec.target, o, error);
  if (r.source.empty() || r.target.empty()) {
    r.status = error;
    return r;
  }
  const Mesh source = io::read_mesh(r.source).mesh, target = io::read_mesh(r.target).mesh;
  r.source_faces = source.num_faces();
  r.target_faces = target.num_faces();
  r.source_vertices = source.num_vertices();
  r.target_vertices = target.num_vertices();

  const std::string stem = slug(spec.name);
  const fs::path glb = o.work / (stem + ".glb"), report = o.work / (stem + ".json"),
                 log = o.work / (stem + ".log");
  const std::vector<std::string> argv{
      o.tool.string(),   "--threads",    std::to_string(o.threads), "morph", r.source.string(),
      r.target.string(), "--frames",     std::to_string(o.frames),  "-o",    glb.string(),
      "--json",          report.string()};
  for (int i = 0; i < o.repeats; ++i) {
    fs::remove(report);
    const ProcessRun run = run_process(argv, log);
    if (i == 0 || run.wall_seconds < r.run.wall_seconds) r.run = run;
  }
  // The command exits 1 when its own end check fails, and still writes the file: measure it then too.
  if (r.run.exit_code != 0)
    r.status = "exit " + std::to_string(r.run.exit_code) + " (see " + log.string() + ")";
  if (fs::exists(report)) {
    std::ifstream in(report);
    r.report = json::parse(in, nullptr, false);
    if (r.report.is_discarded()) r.report = nullptr;
  }
  if (fs::exists(glb)) {
    try {
      r.measured = measure_glb(glb, source, target);
    } catch (const std::exception& e) {
      r.measure_error = e.what();
    }
  } else {
    r.measure_error = "no GLB written";
  }

  if (o.with_peer && !o.peer.empty()) {
    const fs::path peer_json = o.work / (stem + "-openvdb.json");
    fs::remove(peer_json);
    r.peer_run = run_process(
        {o.peer.string(), r.source.string(), r.target.string(), "--frames", std::to_string(o.peer_frames),
         "--threads", std::to_string(o.threads), "--repeats", "1", "--json", peer_json.string()},
        o.work / (stem + "-openvdb.log"));
    if (r.peer_run.exit_code == 0 && fs::exists(peer_json)) {
      std::ifstream in(peer_json);
      const json peer = json::parse(in, nullptr, false);
      if (!peer.is_discarded() && peer.contains("baselines") && !peer["baselines"].empty())
        r.peer_seconds = peer["baselines"][0].value("peer_seconds", -1.0);
    } else {
      r.peer_status = "exit " + std::to_string(r.peer_run.exit_code);
    }
  } else {
    r.peer_status = o.with_peer ? "not built (libopenvdb-dev)" : "not run (--no-peer)";
  }
  return r;
}

// ---- Printing ---------------------------------------------------------------------------------------

std::string percent(std::optional<double> share) {
  if (!share) return "-";
  char text[32];
  const double p = 100 * *share;
  std::snprintf(text, sizeof text, p == 0 ? "0%%" : p < 0.01 ? "%.1e%%" : p < 10 ? "%.2f%%" : "%.1f%%", p);
  return text;
}

std::string number(std::optional<double> v, const char* format = "%.3g") {
  if (!v) return "-";
  if (std::isinf(*v)) return "inf";
  char text[32];
  std::snprintf(text, sizeof text, format, *v);
  return text;
}

/// "bench [tool]": this bench's figure, the tool's own in brackets ("-" when it reports none).
std::string both(const std::string& bench, const std::string& tool) { return bench + " [" + tool + "]"; }

std::optional<double> opt(const std::optional<Measured>& m, double Measured::*field) {
  if (!m) return std::nullopt;
  return (*m).*field;
}

std::optional<double> metamesh_ratio(const PairResult& r) {
  const auto vertices = number_at(r.report, "metamesh.vertices");
  const double larger = std::max(r.source_vertices, r.target_vertices);
  if (!vertices || larger == 0) return std::nullopt;
  return *vertices / larger;
}

void print_tables(const std::vector<PairResult>& results, const Options& o) {
  std::printf("\n## Quality: figures measured here from the GLB [the tool's own report, - when absent]\n\n");
  std::printf(
      "| pair | morph s | meta | folded | slivers | cover | end_ok |\n|---|---|---|---|---|---|---|\n");
  for (const PairResult& r : results) {
    if (r.status != "ok" && !r.measured && r.report.is_null()) continue;
    const json& j = r.report;
    const auto end_ok = at_path(j, "checks.end_ok");
    std::printf(
        "| %s | %.2f | %s | %s | %s | %s | %s |\n", r.spec.name.c_str(), r.run.wall_seconds,
        both(number(metamesh_ratio(r), "%.1fx"), number(number_at(j, "quality.metamesh_ratio"), "%.1fx"))
            .c_str(),
        both(percent(opt(r.measured, &Measured::end_folded)),
             percent(number_at(j, "quality.end_folded_area")))
            .c_str(),
        both(percent(opt(r.measured, &Measured::end_slivers)),
             percent(number_at(j, "quality.end_sliver_faces")))
            .c_str(),
        both(percent(opt(r.measured, &Measured::cover_target_to_end)),
             percent(number_at(j, "quality.end_coverage.target_to_end")))
            .c_str(),
        end_ok && end_ok->is_boolean() ? (end_ok->get<bool>() ? "true" : "false") : "-");
  }
  std::printf(
      "\ntargets: folded <= 0.1%%, slivers <= 1%%, meta <= 2x, cover <= 0.5%% both ways; cover: DST's "
      "samples to the end frame over DST's diagonal\n");

  std::printf("\n## Quality, the rest [the tool's own report]\n\n");
  std::printf(
      "| pair | cover end -> DST | start folded | start slivers | start distance | Dirichlet mean / p95 / "
      "max | refinement converged | end Hausdorff (tool) |\n|---|---|---|---|---|---|---|---|\n");
  for (const PairResult& r : results) {
    if (!r.measured && r.report.is_null()) continue;
    const json& j = r.report;
    std::string dirichlet = "-",
                tool_dirichlet = number(number_at(j, "quality.composite_dirichlet.mean")) + " / " +
                                 number(number_at(j, "quality.composite_dirichlet.p95")) + " / " +
                                 number(number_at(j, "quality.composite_dirichlet.max"));
    if (r.measured)
      dirichlet = number(r.measured->dirichlet.mean) + " / " + number(r.measured->dirichlet.p95) + " / " +
                  number(r.measured->dirichlet.max) +
                  (r.measured->dirichlet.degenerate
                       ? " (" + std::to_string(r.measured->dirichlet.degenerate) + " degenerate)"
                       : std::string());
    const json* converged = at_path(j, "metamesh.converged");
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s |\n", r.spec.name.c_str(),
                both(percent(opt(r.measured, &Measured::cover_end_to_target)),
                     percent(number_at(j, "quality.end_coverage.end_to_target")))
                    .c_str(),
                both(percent(opt(r.measured, &Measured::start_folded)),
                     percent(number_at(j, "quality.start_folded_area")))
                    .c_str(),
                percent(opt(r.measured, &Measured::start_slivers)).c_str(),
                number(opt(r.measured, &Measured::start_distance), "%.1e").c_str(),
                both(dirichlet, tool_dirichlet).c_str(),
                converged && converged->is_boolean() ? (converged->get<bool>() ? "true" : "false") : "-",
                percent(number_at(j, "checks.end_hausdorff")).c_str());
  }
  std::printf(
      "\ntargets: start folded 0, Dirichlet mean <= 12 with a finite max; Dirichlet here: the faces whole "
      "throughout (GLB fixed part), DST scaled to SRC's area; mean over the faces of finite energy, "
      "degenerate: zero area at either end in float\n");

  std::printf(
      "\n## Speed and memory: `genusmap --threads %d morph SRC DST --frames %d -o OUT.glb --json R.json`, "
      "one process, best of %d\n\n",
      o.threads, o.frames, o.repeats);
  std::printf(
      "| pair | faces (both) | morph s | s / 100k faces | peak MiB | B / face | report total s | checks s "
      "| OpenVDB s | OpenVDB / genusmap | status |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const PairResult& r : results) {
    if (r.input_faces() == 0) {
      std::printf("| %s | - | - | - | - | - | - | - | - | - | %s |\n", r.spec.name.c_str(), r.status.c_str());
      continue;
    }
    const double faces = r.input_faces();
    std::optional<double> ratio;
    if (r.peer_seconds && *r.peer_seconds > 0 && r.run.wall_seconds > 0)
      ratio = *r.peer_seconds / r.run.wall_seconds;
    std::printf("| %s | %.0f | %.2f | %.2f | %.0f | %.0f | %s | %s | %s | %s | %s |\n", r.spec.name.c_str(),
                faces, r.run.wall_seconds, r.run.wall_seconds / (faces / 1e5), r.run.peak_rss_mib,
                r.run.peak_rss_mib * 1024 * 1024 / faces,
                number(number_at(r.report, "seconds.total"), "%.2f").c_str(),
                number(number_at(r.report, "seconds.checks"), "%.2f").c_str(),
                r.peer_seconds ? number(r.peer_seconds, "%.2f").c_str() : r.peer_status.c_str(),
                number(ratio, "%.1fx").c_str(), r.status.c_str());
  }
  std::printf(
      "\ntargets: <= 1 s per 100k input faces on 2 threads, <= 1024 B per input face, >= 8x faster than "
      "OpenVDB.\nmorph s: wall time of the whole command (import, map, keyframes, checks, GLB). OpenVDB s: "
      "openvdb_peer_bench's level sets + morph + meshing of %d frames (voxel 1%% of the box, target fitted "
      "onto the source), its import not counted.\n",
      o.peer_frames);
}

json result_json(const PairResult& r, const Options& o) {
  json j = {{"name", r.spec.name},
            {"status", r.status},
            {"source", r.source.string()},
            {"target", r.target.string()},
            {"source_faces", r.source_faces},
            {"target_faces", r.target_faces},
            {"source_vertices", r.source_vertices},
            {"target_vertices", r.target_vertices},
            {"threads", o.threads},
            {"frames", o.frames},
            {"exit_code", r.run.exit_code},
            {"wall_seconds", r.run.wall_seconds},
            {"peak_rss_mib", r.run.peak_rss_mib}};
  if (r.input_faces() > 0) {
    j["seconds_per_100k_faces"] = r.run.wall_seconds / (r.input_faces() / 1e5);
    j["peak_bytes_per_face"] = r.run.peak_rss_mib * 1024 * 1024 / r.input_faces();
  }
  json tool = json::object();
  for (const char* key :
       {"quality.end_folded_area", "quality.start_folded_area", "quality.end_sliver_faces",
        "quality.metamesh_ratio", "quality.composite_dirichlet.mean", "quality.composite_dirichlet.p95",
        "quality.composite_dirichlet.max", "quality.end_coverage.target_to_end",
        "quality.end_coverage.end_to_target", "checks.end_ok", "checks.end_hausdorff", "checks.end_genus",
        "metamesh.vertices", "metamesh.converged"}) {
    const json* v = at_path(r.report, key);
    tool[key] = v ? *v : json(nullptr);
  }
  if (const json* seconds = at_path(r.report, "seconds")) tool["seconds"] = *seconds;
  j["report"] = tool;
  if (const auto ratio = metamesh_ratio(r)) j["metamesh_ratio"] = *ratio;
  if (r.measured) {
    const Measured& m = *r.measured;
    auto finite = [](double v) { return std::isfinite(v) ? json(v) : json("inf"); };
    j["measured"] = {{"end_folded_area", m.end_folded},
                     {"start_folded_area", m.start_folded},
                     {"end_sliver_faces", m.end_slivers},
                     {"start_sliver_faces", m.start_slivers},
                     {"end_coverage",
                      {{"target_to_end", m.cover_target_to_end}, {"end_to_target", m.cover_end_to_target}}},
                     {"start_distance", m.start_distance},
                     {"fixed_composite_dirichlet",
                      {{"mean", finite(m.dirichlet.mean)},
                       {"p95", finite(m.dirichlet.p95)},
                       {"max", finite(m.dirichlet.max)},
                       {"faces", m.dirichlet.faces},
                       {"degenerate", m.dirichlet.degenerate}}},
                     {"end_faces", m.end_faces},
                     {"seconds", m.seconds}};
  } else {
    j["measured"] = nullptr;
    j["measure_error"] = r.measure_error;
  }
  j["openvdb"] = {{"frames", o.peer_frames}, {"status", r.peer_seconds ? "ok" : r.peer_status}};
  if (r.peer_seconds) {
    j["openvdb"]["seconds"] = *r.peer_seconds;
    j["openvdb"]["process_wall_seconds"] = r.peer_run.wall_seconds;
    j["openvdb"]["peak_rss_mib"] = r.peer_run.peak_rss_mib;
    if (r.run.wall_seconds > 0) j["openvdb"]["ratio"] = *r.peer_seconds / r.run.wall_seconds;
  }
  return j;
}

/// The 1-minute load average: above the thread count, other work disturbed the timings.
double load_average() {
  std::ifstream in("/proc/loadavg");
  double load = 0;
  in >> load;
  return load;
}

int usage(const std::string& error) {
  std::fprintf(stderr,
               "real_pairs_bench: %s\nusage: real_pairs_bench [--tool PATH] [--peer PATH] [--meshes DIR]\n"
               "         [--threads N] [--frames N] [--peer-frames N] [--repeats R] [--only TEXT] "
               "[--no-peer] [--no-generated]\n"
               "         [--no-refined] [--work DIR] [--json FILE]\n",
               error.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) try {
  Options o;
#ifdef GENUSMAP_TOOL
  o.tool = GENUSMAP_TOOL;
#endif
#ifdef GENUSMAP_OPENVDB_PEER_BENCH
  o.peer = GENUSMAP_OPENVDB_PEER_BENCH;
#endif
#ifdef GENUSMAP_SHARED_MESHES
  o.meshes = GENUSMAP_SHARED_MESHES;
#endif
  bool keep = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    auto count = [&](int& value) {
      value = std::atoi(argv[++i]);
      return value >= 1;
    };
    if (arg == "--tool" && has_value)
      o.tool = argv[++i];
    else if (arg == "--peer" && has_value)
      o.peer = argv[++i];
    else if (arg == "--meshes" && has_value)
      o.meshes = argv[++i];
    else if (arg == "--work" && has_value)
      o.work = argv[++i], keep = true;
    else if (arg == "--json" && has_value)
      o.json_path = argv[++i];
    else if (arg == "--only" && has_value)
      o.only = argv[++i];
    else if (arg == "--threads" && has_value) {
      if (!count(o.threads)) return usage("--threads takes a count >= 1");
    } else if (arg == "--frames" && has_value) {
      if (!count(o.frames) || o.frames < 2) return usage("--frames takes a count >= 2");
    } else if (arg == "--peer-frames" && has_value) {
      if (!count(o.peer_frames)) return usage("--peer-frames takes a count >= 1");
    } else if (arg == "--repeats" && has_value) {
      if (!count(o.repeats)) return usage("--repeats takes a count >= 1");
    } else if (arg == "--no-peer")
      o.with_peer = false;
    else if (arg == "--no-generated")
      o.generated = false;
    else if (arg == "--no-refined")
      o.refined = false;
    else
      return usage("unknown argument " + arg);
  }
  if (o.peer_frames == 0) o.peer_frames = o.frames;
  if (o.tool.empty() || !fs::exists(o.tool))
    return usage("the genusmap tool was not found: give --tool PATH");
  if (!o.peer.empty() && !fs::exists(o.peer)) o.peer.clear();
  const bool have_meshes = !o.meshes.empty() && fs::is_directory(o.meshes);
  if (o.work.empty())
    o.work = fs::temp_directory_path() / ("genusmap-real-pairs-" + std::to_string(::getpid()));
  fs::create_directories(o.work);

  std::printf(
      "real_pairs_bench: %s, %d threads, %d keyframes; inputs and outputs in %s; load average %.2f on %u "
      "cores\n",
      o.tool.c_str(), o.threads, o.frames, o.work.c_str(), load_average(),
      std::thread::hardware_concurrency());
  if (!have_meshes)
    std::printf("skipped: the shared mesh pairs and the refined pair (%s is absent)\n",
                o.meshes.empty() ? "../shared/meshes" : o.meshes.c_str());
  if (o.peer.empty())
    std::printf(
        "OpenVDB peer: %s\n",
        o.with_peer ? "openvdb_peer_bench not built (libopenvdb-dev), ratios not measured" : "--no-peer");
  std::fflush(stdout);

  std::vector<PairResult> results;
  json out = {{"bench", "real_pairs_bench"},
              {"tool", o.tool.string()},
              {"threads", o.threads},
              {"frames", o.frames},
              {"peer_frames", o.peer_frames},
              {"repeats", o.repeats},
              {"load_average_start", load_average()},
              {"pairs", json::array()},
              {"skipped", json::array()}};
  for (const PairSpec& spec : pair_specs(o)) {
    if (!o.only.empty() && spec.name.find(o.only) == std::string::npos) continue;
    if (spec.shared && !have_meshes) {
      out["skipped"].push_back(spec.name);
      continue;
    }
    std::printf("%s ...", spec.name.c_str());
    std::fflush(stdout);
    try {
      results.push_back(run_pair(spec, o));
    } catch (const std::exception& e) {
      PairResult failed;
      failed.spec = spec;
      failed.status = e.what();
      results.push_back(failed);
    }
    const PairResult& r = results.back();
    std::printf(" %s: %.2f s, %.0f MiB", r.status.c_str(), r.run.wall_seconds, r.run.peak_rss_mib);
    if (r.peer_seconds) std::printf("; OpenVDB %.2f s", *r.peer_seconds);
    if (!r.measure_error.empty()) std::printf("; GLB not measured: %s", r.measure_error.c_str());
    std::printf("\n");
    std::fflush(stdout);
    out["pairs"].push_back(result_json(r, o));
  }
  print_tables(results, o);
  std::printf("\nload average %.2f at the end (timings are wall times: a busy machine inflates them)\n",
              load_average());
  out["load_average_end"] = load_average();

  if (!o.json_path.empty()) {
    std::ofstream file(o.json_path);
    file << out.dump(2) << '\n';
    if (!file)
      std::fprintf(stderr, "real_pairs_bench: cannot write %s\n", o.json_path.c_str());
    else
      std::printf("\nwrote %s\n", o.json_path.c_str());
  }
  if (!keep) {
    std::error_code ignored;
    fs::remove_all(o.work, ignored);
  }
  std::printf("peak memory of this bench process %.0f MiB (the figures above are the tool's processes)\n",
              bench::peak_rss_mib());
  return 0;
} catch (const std::exception& e) {
  std::printf("bench stopped: %s\n", e.what());
  return 1;
}
