#include "mesh.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "errors.h"
#include "half_edge_buckets.h"

namespace genusmap {

namespace {

std::string edge_name(Index a, Index b) { return "(" + std::to_string(a) + ", " + std::to_string(b) + ")"; }

// Lowers `target` to `value` when value is smaller; lets parallel loops report the first defect
// in index order, so error messages do not depend on thread scheduling.
void atomic_min(std::atomic<Index>& target, Index value) {
  Index current = target.load(std::memory_order_relaxed);
  while (value < current && !target.compare_exchange_weak(current, value)) {
  }
}

}  // namespace

Mesh::Mesh(std::span<const double> positions, std::span<const Index> triangles)
    : triangles_(triangles.begin(), triangles.end()) {
  assert(positions.size() % 3 == 0 && triangles.size() % 3 == 0);
  const std::size_t n = positions.size() / 3;
  x_.resize(n);
  y_.resize(n);
  z_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    x_[i] = positions[3 * i];
    y_[i] = positions[3 * i + 1];
    z_[i] = positions[3 * i + 2];
  }
}

void Mesh::set_position(Index v, const Eigen::Vector3d& p) {
  x_[v] = p.x();
  y_[v] = p.y();
  z_[v] = p.z();
}

Index Mesh::add_vertex(const Eigen::Vector3d& p) {
  x_.push_back(p.x());
  y_.push_back(p.y());
  z_.push_back(p.z());
  if (has_corner_table_) vertex_corner_.push_back(kInvalid);
  return num_vertices() - 1;
}

Index Mesh::add_face(Index a, Index b, Index c) {
  triangles_.insert(triangles_.end(), {a, b, c});
  has_corner_table_ = false;
  opposite_.clear();
  vertex_corner_.clear();
  return num_faces() - 1;
}

void Mesh::flip_face(Index f) {
  std::swap(triangles_[3 * f + 1], triangles_[3 * f + 2]);
  has_corner_table_ = false;
  opposite_.clear();
  vertex_corner_.clear();
}

void Mesh::build_corner_table() {
  has_corner_table_ = false;
  opposite_.clear();
  vertex_corner_.clear();
  const Index nv = num_vertices();
  const Index nc = num_corners();
  const Index nf = num_faces();

  std::atomic<Index> bad_face{kInvalid};
  tbb::parallel_for(tbb::blocked_range<Index>(0, nf), [&](const tbb::blocked_range<Index>& r) {
    for (Index f = r.begin(); f != r.end(); ++f) {
      const Index a = triangles_[3 * f], b = triangles_[3 * f + 1], c = triangles_[3 * f + 2];
      if (a >= nv || b >= nv || c >= nv || a == b || b == c || c == a) {
        atomic_min(bad_face, f);
        break;
      }
    }
  });
  if (bad_face != kInvalid) {
    const Index f = bad_face;
    const Index a = triangles_[3 * f], b = triangles_[3 * f + 1], c = triangles_[3 * f + 2];
    if (a >= nv || b >= nv || c >= nv)
      throw TopologyError("face " + std::to_string(f) + " refers to a vertex index out of range (" +
                          std::to_string(nv) + " vertices)");
    throw TopologyError("face " + std::to_string(f) + " repeats a vertex");
  }

  const detail::HalfEdgeBuckets buckets =
      detail::bucket_half_edges(triangles_, nv, [](Index) { return false; });
  const auto& offset = buckets.offset;
  const auto& half_edges = buckets.corners;

  opposite_.assign(nc, kInvalid);
  std::atomic<Index> bad_corner{kInvalid};
  tbb::parallel_for(tbb::blocked_range<Index>(0, nc, 4096), [&](const tbb::blocked_range<Index>& r) {
    for (Index c = r.begin(); c != r.end(); ++c) {
      const Index a = triangles_[next(c)], b = triangles_[prev(c)];
      Index same = 0, reverse = 0, match = kInvalid;
      for (Index k = offset[a]; k < offset[a + 1]; ++k) same += triangles_[prev(half_edges[k])] == b;
      for (Index k = offset[b]; k < offset[b + 1]; ++k) {
        if (triangles_[prev(half_edges[k])] == a) {
          ++reverse;
          match = half_edges[k];
        }
      }
      if (same == 1 && reverse <= 1)
        opposite_[c] = match;
      else
        atomic_min(bad_corner, c);
    }
  });
  if (bad_corner != kInvalid) {
    const Index c = bad_corner;
    const Index a = triangles_[next(c)], b = triangles_[prev(c)];
    Index count = 0;
    for (Index k = offset[a]; k < offset[a + 1]; ++k) count += triangles_[prev(half_edges[k])] == b;
    for (Index k = offset[b]; k < offset[b + 1]; ++k) count += triangles_[prev(half_edges[k])] == a;
    opposite_.clear();
    if (count > 2)
      throw TopologyError("edge " + edge_name(a, b) + " is shared by " + std::to_string(count) +
                          " faces (non-manifold edge)");
    throw TopologyError("the two faces on edge " + edge_name(a, b) +
                        " have opposite orientations (inconsistent orientation)");
  }

  vertex_corner_.assign(nv, kInvalid);
  for (Index c = nc; c-- > 0;) vertex_corner_[triangles_[c]] = c;
  for (Index c = 0; c < nc; ++c)
    if (opposite_[next(c)] == kInvalid) vertex_corner_[triangles_[c]] = c;
  has_corner_table_ = true;

  // A manifold vertex's faces form one fan: the walk from its corner must meet all of them.
  std::atomic<Index> bad_vertex{kInvalid};
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, 4096), [&](const tbb::blocked_range<Index>& r) {
    for (Index v = r.begin(); v != r.end(); ++v) {
      const Index degree = offset[v + 1] - offset[v];
      const Index start = vertex_corner_[v];
      if (start == kInvalid) continue;
      Index walked = 0;
      for (Index c = start; c != kInvalid && walked <= degree;) {
        ++walked;
        c = swing_next(c);
        if (c == start) break;
      }
      if (walked != degree) atomic_min(bad_vertex, v);
    }
  });
  if (bad_vertex != kInvalid) {
    has_corner_table_ = false;
    opposite_.clear();
    vertex_corner_.clear();
    throw TopologyError("vertex " + std::to_string(bad_vertex.load()) +
                        " is non-manifold: its faces form more than one fan");
  }
}

bool Mesh::is_boundary_vertex(Index v) const {
  const Index c = vertex_corner_[v];
  return c != kInvalid && swing_prev(c) == kInvalid;
}

Index Mesh::find_half_edge(Index a, Index b) const {
  const Index start = vertex_corner_[a];
  if (start == kInvalid) return kInvalid;
  for (Index c = start;;) {
    if (triangles_[next(c)] == b) return prev(c);
    c = swing_next(c);
    if (c == kInvalid || c == start) return kInvalid;
  }
}

void Mesh::normalize_vertex_corner(Index v) {
  const Index start = vertex_corner_[v];
  if (start == kInvalid) return;
  Index c = start;
  for (Index p = swing_prev(c); p != kInvalid && p != start; p = swing_prev(p)) c = p;
  // Interior vertex: any corner will do, keep the given one.
  vertex_corner_[v] = swing_prev(c) == kInvalid ? c : start;
}

Index Mesh::split_edge(Index c, double t) {
  assert(has_corner_table_);
  const Index cn = next(c), cp = prev(c);
  const Index v0 = triangles_[c], p = triangles_[cn], q = triangles_[cp];
  const Index o = opposite_[c];
  const Index m = add_vertex((1.0 - t) * position(p) + t * position(q));

  // Face of c: (v0, p, q) -> (v0, p, m) and new (v0, m, q).
  const Index a_out = opposite_[cn];  // across q -> v0
  triangles_[cp] = m;
  const Index f2 = num_faces();
  triangles_.insert(triangles_.end(), {v0, m, q});
  opposite_.insert(opposite_.end(), {kInvalid, a_out, cn});
  const Index d0 = 3 * f2, d1 = d0 + 1, d2 = d0 + 2;
  opposite_[cn] = d2;
  if (a_out != kInvalid) opposite_[a_out] = d1;
  vertex_corner_[q] = d2;
  vertex_corner_[m] = d1;

  if (o == kInvalid) {
    opposite_[c] = kInvalid;
  } else {
    // Face of o: (w, q, p) -> (w, q, m) and new (w, m, p).
    const Index on = next(o), op = prev(o);
    const Index w = triangles_[o];
    const Index a2_out = opposite_[on];  // across p -> w
    triangles_[op] = m;
    const Index f3 = num_faces();
    triangles_.insert(triangles_.end(), {w, m, p});
    opposite_.insert(opposite_.end(), {c, a2_out, on});
    const Index e0 = 3 * f3, e1 = e0 + 1, e2 = e0 + 2;
    opposite_[c] = e0;
    opposite_[o] = d0;
    opposite_[d0] = o;
    opposite_[on] = e2;
    if (a2_out != kInvalid) opposite_[a2_out] = e1;
    vertex_corner_[p] = e2;
    normalize_vertex_corner(w);
  }
  for (Index v : {v0, p, q, m}) normalize_vertex_corner(v);
  return m;
}

Index Mesh::split_face(Index f, double b0, double b1, double b2) {
  assert(has_corner_table_);
  const Index k0 = 3 * f, k1 = k0 + 1, k2 = k0 + 2;
  const Index a = triangles_[k0], b = triangles_[k1], c = triangles_[k2];
  const Index m = add_vertex(b0 * position(a) + b1 * position(b) + b2 * position(c));
  const Index o0 = opposite_[k0], o1 = opposite_[k1];  // across b -> c and c -> a

  // (a, b, c) -> (a, b, m), (b, c, m), (c, a, m)
  triangles_[k2] = m;
  const Index g = 3 * num_faces();
  triangles_.insert(triangles_.end(), {b, c, m, c, a, m});
  // corners g..g+2 = (b, c, m), g+3..g+5 = (c, a, m)
  opposite_.insert(opposite_.end(), {g + 4, k0, o0, k1, g, o1});
  opposite_[k0] = g + 1;
  opposite_[k1] = g + 3;
  if (o0 != kInvalid) opposite_[o0] = g + 2;
  if (o1 != kInvalid) opposite_[o1] = g + 5;
  vertex_corner_[c] = g + 1;
  vertex_corner_[m] = k2;
  for (Index v : {a, b, c}) normalize_vertex_corner(v);
  return m;
}

Mesh::CutResult Mesh::cut_along_loop(std::span<const Index> loop) {
  assert(has_corner_table_);
  const std::size_t k = loop.size();
  if (k < 3) throw TopologyError("a cut loop needs at least 3 vertices");
  {
    std::vector<Index> sorted(loop.begin(), loop.end());
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
      throw TopologyError("a cut loop visits a vertex twice");
    if (sorted.back() >= num_vertices()) throw TopologyError("a cut loop vertex is out of range");
  }
  std::vector<Index> left_corner(k), right_corner(k);
  for (std::size_t i = 0; i < k; ++i) {
    const Index a = loop[i], b = loop[(i + 1) % k];
    left_corner[i] = find_half_edge(a, b);
    if (left_corner[i] == kInvalid)
      throw TopologyError("cut loop edge " + edge_name(a, b) + " is not an edge of the mesh");
    right_corner[i] = opposite_[left_corner[i]];
    if (right_corner[i] == kInvalid)
      throw TopologyError("cut loop edge " + edge_name(a, b) + " is a boundary edge");
  }
  // The wedge of faces right of the path at loop[i], from edge loop[i]->loop[i+1] to
  // loop[i-1]->loop[i]. Collected before any vertex is replaced.
  std::vector<std::vector<Index>> wedges(k);
  for (std::size_t i = 0; i < k; ++i) {
    const Index before = loop[(i + k - 1) % k];
    const Index start = prev(right_corner[i]);
    for (Index c = start;;) {
      wedges[i].push_back(c);
      if (triangles_[next(c)] == before) break;
      c = swing_next(c);
      if (c == kInvalid || c == start)
        throw TopologyError("cut loop does not separate the faces around vertex " + std::to_string(loop[i]));
    }
  }
  CutResult result;
  result.left.assign(loop.begin(), loop.end());
  for (std::size_t i = 0; i < k; ++i) {
    const Index copy = add_vertex(position(loop[i]));
    for (Index c : wedges[i]) triangles_[c] = copy;
    vertex_corner_[copy] = wedges[i].front();
    vertex_corner_[loop[i]] = next(left_corner[i]);
    result.right.push_back(copy);
  }
  for (std::size_t i = 0; i < k; ++i) {
    opposite_[left_corner[i]] = kInvalid;
    opposite_[right_corner[i]] = kInvalid;
  }
  for (std::size_t i = 0; i < k; ++i) {
    normalize_vertex_corner(result.left[i]);
    normalize_vertex_corner(result.right[i]);
  }
  return result;
}

Mesh::FillPatch Mesh::fan_patch(const Mesh& mesh, std::span<const Index> loop) {
  FillPatch patch;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (Index v : loop) centre += mesh.position(v);
  centre /= double(loop.size());
  patch.interior_positions = {centre.x(), centre.y(), centre.z()};
  const Index k = static_cast<Index>(loop.size());
  for (Index i = 0; i < k; ++i) patch.triangles.insert(patch.triangles.end(), {(i + 1) % k, i, k});
  return patch;
}

Index Mesh::fill_boundary_loop(std::span<const Index> loop, const FillPatch& patch) {
  assert(has_corner_table_);
  const Index k = static_cast<Index>(loop.size());
  const Index interior = static_cast<Index>(patch.interior_positions.size() / 3);
  const Index nv = num_vertices();
  const Index first_corner = num_corners();
  if (k < 3 || patch.triangles.empty() || patch.triangles.size() % 3 != 0)
    throw TopologyError("a fill patch needs a loop of at least 3 vertices and whole triangles");

  std::vector<Index> boundary_corner(k);
  for (Index i = 0; i < k; ++i) {
    const Index a = loop[i], b = loop[(i + 1) % k];
    const Index c = a < nv && b < nv ? find_half_edge(a, b) : kInvalid;
    if (c == kInvalid || opposite_[c] != kInvalid)
      throw TopologyError("fill loop edge " + edge_name(a, b) + " is not a boundary edge");
    boundary_corner[i] = c;
  }
  std::vector<Index> global(patch.triangles.size());
  for (std::size_t i = 0; i < patch.triangles.size(); ++i) {
    const Index l = patch.triangles[i];
    if (l >= k + interior) throw TopologyError("fill patch index out of range");
    global[i] = l < k ? loop[l] : nv + (l - k);
  }
  // Match every patch half-edge with its reverse, inside the patch or on the loop, before
  // changing anything, so a patch that does not fit leaves the mesh untouched.
  using HalfEdge = std::tuple<Index, Index, Index>;  // origin, target, corner
  std::vector<HalfEdge> half_edges;
  for (Index i = 0; i < global.size(); ++i) {
    const Index base = i - i % 3;
    const Index a = global[base + (i % 3 + 1) % 3], b = global[base + (i % 3 + 2) % 3];
    if (a == b) throw TopologyError("fill patch has a face with a repeated vertex");
    half_edges.emplace_back(a, b, first_corner + i);
  }
  for (Index i = 0; i < k; ++i) half_edges.emplace_back(loop[i], loop[(i + 1) % k], boundary_corner[i]);
  std::sort(half_edges.begin(), half_edges.end());
  for (std::size_t i = 1; i < half_edges.size(); ++i)
    if (std::get<0>(half_edges[i]) == std::get<0>(half_edges[i - 1]) &&
        std::get<1>(half_edges[i]) == std::get<1>(half_edges[i - 1]))
      throw TopologyError("fill patch repeats the half-edge " +
                          edge_name(std::get<0>(half_edges[i]), std::get<1>(half_edges[i])));
  std::vector<std::pair<Index, Index>> links;
  for (const auto& [a, b, corner] : half_edges) {
    const auto it = std::lower_bound(half_edges.begin(), half_edges.end(), HalfEdge{b, a, 0});
    if (it == half_edges.end() || std::get<0>(*it) != b || std::get<1>(*it) != a)
      throw TopologyError("fill patch does not close the loop at edge " + edge_name(a, b));
    links.emplace_back(corner, std::get<2>(*it));
  }

  for (Index i = 0; i < interior; ++i)
    add_vertex({patch.interior_positions[3 * i], patch.interior_positions[3 * i + 1],
                patch.interior_positions[3 * i + 2]});
  triangles_.insert(triangles_.end(), global.begin(), global.end());
  opposite_.resize(triangles_.size(), kInvalid);
  for (const auto& [corner, other] : links) opposite_[corner] = other;
  for (Index c = first_corner; c < num_corners(); ++c)
    if (vertex_corner_[triangles_[c]] == kInvalid) vertex_corner_[triangles_[c]] = c;
  for (Index v : loop) normalize_vertex_corner(v);
  for (Index v = nv; v < num_vertices(); ++v) normalize_vertex_corner(v);
  return first_corner / 3;
}

std::vector<std::vector<Index>> Mesh::boundary_loops() const {
  assert(has_corner_table_);
  std::vector<Index> outgoing(num_vertices(), kInvalid);
  for (Index c = 0; c < num_corners(); ++c)
    if (opposite_[c] == kInvalid) outgoing[triangles_[next(c)]] = c;
  std::vector<std::vector<Index>> loops;
  std::vector<char> seen(num_vertices(), 0);
  for (Index v = 0; v < num_vertices(); ++v) {
    if (outgoing[v] == kInvalid || seen[v]) continue;
    std::vector<Index> loop;
    for (Index u = v; !seen[u]; u = triangles_[prev(outgoing[u])]) {
      seen[u] = 1;
      loop.push_back(u);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::size_t Mesh::memory_bytes() const {
  return (x_.capacity() + y_.capacity() + z_.capacity()) * sizeof(double) +
         (triangles_.capacity() + opposite_.capacity() + vertex_corner_.capacity()) * sizeof(Index);
}

std::vector<std::string> check_invariants(const Mesh& mesh) {
  std::vector<std::string> problems;
  auto report = [&](std::string what) {
    if (problems.size() < 20) problems.push_back(std::move(what));
  };
  const Index nv = mesh.num_vertices(), nc = mesh.num_corners();
  if (mesh.x().size() != nv || mesh.y().size() != nv || mesh.z().size() != nv)
    report("coordinate arrays differ in length");
  for (Index c = 0; c < nc; ++c)
    if (mesh.vertex(c) >= nv) report("corner " + std::to_string(c) + " has a dangling vertex index");
  if (!problems.empty()) return problems;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Index a = mesh.vertex(3 * f), b = mesh.vertex(3 * f + 1), c = mesh.vertex(3 * f + 2);
    if (a == b || b == c || c == a) report("face " + std::to_string(f) + " repeats a vertex");
  }
  if (!mesh.has_corner_table()) return problems;
  if (mesh.opposites().size() != nc) {
    report("opposite array has the wrong length");
    return problems;
  }
  if (mesh.vertex_corners().size() != nv) {
    report("vertex corner array has the wrong length");
    return problems;
  }
  std::vector<Index> degree(nv, 0);
  for (Index c = 0; c < nc; ++c) {
    ++degree[mesh.vertex(c)];
    const Index o = mesh.opposite(c);
    if (o == kInvalid) continue;
    const std::string name = "corner " + std::to_string(c);
    if (o >= nc) {
      report(name + " has a dangling opposite");
      continue;
    }
    if (mesh.opposite(o) != c) report(name + ": opposite is not mutual");
    if (Mesh::face(o) == Mesh::face(c)) report(name + ": opposite in the same face");
    if (mesh.vertex(Mesh::next(c)) != mesh.vertex(Mesh::prev(o)) ||
        mesh.vertex(Mesh::prev(c)) != mesh.vertex(Mesh::next(o)))
      report(name + ": opposite edge does not reverse it (orientation or vertex mismatch)");
  }
  for (Index v = 0; v < nv; ++v) {
    const Index start = mesh.vertex_corner(v);
    const std::string name = "vertex " + std::to_string(v);
    if (start == kInvalid) {
      if (degree[v] != 0) report(name + " has faces but no corner");
      continue;
    }
    if (start >= nc || mesh.vertex(start) != v) {
      report(name + ": its corner is not at the vertex");
      continue;
    }
    Index walked = 0;
    bool boundary = false;
    for (Index c = start; walked <= degree[v];) {
      ++walked;
      c = mesh.swing_next(c);
      if (c == kInvalid) {
        boundary = true;
        break;
      }
      if (c == start) break;
      if (mesh.vertex(c) != v) {
        report(name + ": fan walk leaves the vertex");
        break;
      }
    }
    if (boundary && mesh.swing_prev(start) != kInvalid)
      report(name + ": boundary vertex corner is not the start of its fan");
    if (walked != degree[v])
      report(name + ": fan reaches " + std::to_string(walked) + " of its " + std::to_string(degree[v]) +
             " faces");
  }
  return problems;
}

}  // namespace genusmap
