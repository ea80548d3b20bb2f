#include "alignment.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "geometry.h"
#include "portable_math.h"
#include "spatial_index.h"

namespace genusmap {

namespace {

using Points = std::vector<Eigen::Vector3d>;

Eigen::Vector3d corner(const Mesh& mesh, Index f, int k) { return mesh.position(mesh.vertex(3 * f + k)); }

/// n points spread over the surface by area, with their faces' unit normals: point k lies at the
/// fraction (k + 1/2) / n of the cumulative area (faces in order), at a barycentric position from
/// the R2 low-discrepancy sequence. The same points whatever the schedule.
struct SurfaceSamples {
  Points points, normals;
};

Eigen::Vector3d face_normal(const Mesh& mesh, Index f) {
  const Eigen::Vector3d a = corner(mesh, f, 0);
  const Eigen::Vector3d n = (corner(mesh, f, 1) - a).cross(corner(mesh, f, 2) - a);
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

SurfaceSamples surface_samples_by_area(const Mesh& mesh, std::size_t n) {
  std::vector<double> cumulative(mesh.num_faces());
  double total = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = corner(mesh, f, 0);
    total += 0.5 * (corner(mesh, f, 1) - a).cross(corner(mesh, f, 2) - a).norm();
    cumulative[f] = total;
  }
  SurfaceSamples samples{Points(n), Points(n)};
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t k = r.begin(); k < r.end(); ++k) {
          const double at = (double(k) + 0.5) / double(n) * total;
          const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), at);
          const Index f = Index(std::min<std::ptrdiff_t>(it - cumulative.begin(), mesh.num_faces() - 1));
          // R2 sequence (the plastic number's powers), folded into the triangle.
          double u = std::fmod(0.5 + 0.7548776662466927 * double(k), 1.0);
          double v = std::fmod(0.5 + 0.5698402909980532 * double(k), 1.0);
          if (u + v > 1) u = 1 - u, v = 1 - v;
          const Eigen::Vector3d a = corner(mesh, f, 0);
          samples.points[k] = a + u * (corner(mesh, f, 1) - a) + v * (corner(mesh, f, 2) - a);
          samples.normals[k] = face_normal(mesh, f);
        }
      });
  return samples;
}

struct Similarity {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double scale = 1;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d forward(const Eigen::Vector3d& p) const { return scale * (rotation * p) + translation; }
  Eigen::Vector3d inverse(const Eigen::Vector3d& p) const {
    return rotation.transpose() * (p - translation) / scale;
  }
};

/// Where closest points on one mesh are found: its exact surface (a tree), or the tangent planes of
/// a cloud of its samples (the nearest sample by brute force, distance to its plane). The cloud is
/// what candidate starts are scored and refined on: their points lie far from the surface, where a
/// tree query visits most of the tree, and a few hundred samples are cheaper to scan.
class SurfaceProxy {
public:
  SurfaceProxy(const Mesh& mesh, const TriangleTree3& tree) : mesh_(&mesh), tree_(&tree) {}
  explicit SurfaceProxy(const SurfaceSamples& cloud) : points_(cloud.points), normals_(cloud.normals) {
    for (Eigen::ArrayXd& c : coordinates_) c.resize(Eigen::Index(cloud.points.size()));
    for (std::size_t i = 0; i < cloud.points.size(); ++i)
      for (int k = 0; k < 3; ++k) coordinates_[k][Eigen::Index(i)] = cloud.points[i][k];
  }

  struct Closest {
    Eigen::Vector3d point, normal;
    double d2;
  };
  Closest closest(const Eigen::Vector3d& p, Index& hint) const {
    if (tree_) {
      const TriangleTree3::Hit h = tree_->closest(p, hint);
      return {h.point, face_normal(*mesh_, h.face), h.distance * h.distance};
    }
    Eigen::Index nearest = 0;
    ((coordinates_[0] - p.x()).square() + (coordinates_[1] - p.y()).square() +
     (coordinates_[2] - p.z()).square())
        .minCoeff(&nearest);
    const Eigen::Vector3d n = normals_[std::size_t(nearest)];
    const double along = n.dot(p - points_[std::size_t(nearest)]);
    return {p - along * n, n, along * along};
  }

private:
  const Mesh* mesh_ = nullptr;
  const TriangleTree3* tree_ = nullptr;
  Points points_, normals_;
  std::array<Eigen::ArrayXd, 3> coordinates_;  // the cloud's x, y, z (scanned together)
};

/// Closest points both ways between the two meshes' sample sets and the other mesh's proxy: the
/// symmetric trimmed distance of a similarity and the pairs it keeps.
class SymmetricDistance {
public:
  SymmetricDistance(SurfaceProxy source, SurfaceProxy target, Points source_points, Points target_points,
                    double trim)
      : source_(std::move(source)),
        target_(std::move(target)),
        source_points_(std::move(source_points)),
        target_points_(std::move(target_points)),
        trim_(trim) {}

  /// Pairs (DST point in DST's frame, SRC point) of the kept nearest fraction of each direction,
  /// with the unit normal (in SRC's frame) at the closest point.
  struct Pairs {
    Eigen::Matrix3Xd target, source, normal;
  };

  /// Trimmed RMS distance in SRC's frame: DST's samples moved onto SRC, SRC's samples against DST
  /// moved (queried in DST's frame, scaled back). pairs: filled when given.
  double evaluate(const Similarity& s, Pairs* pairs) const {
    const std::size_t nt = target_points_.size(), ns = source_points_.size();
    std::vector<Eigen::Vector3d> hit(nt + ns), normal(nt + ns);
    std::vector<double> d2(nt + ns);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, nt + ns, 64), [&](const tbb::blocked_range<std::size_t>& r) {
          Index hint = kInvalid;
          for (std::size_t i = r.begin(); i < r.end(); ++i) {
            if (i < nt) {
              const SurfaceProxy::Closest c = source_.closest(s.forward(target_points_[i]), hint);
              hit[i] = c.point, normal[i] = c.normal, d2[i] = c.d2;
            } else {
              const SurfaceProxy::Closest c = target_.closest(s.inverse(source_points_[i - nt]), hint);
              hit[i] = c.point, normal[i] = s.rotation * c.normal, d2[i] = s.scale * s.scale * c.d2;
            }
          }
        });
    const std::vector<std::size_t> kept_target = nearest(d2, 0, nt), kept_source = nearest(d2, nt, nt + ns);
    double sum = 0;
    for (const std::size_t i : kept_target) sum += d2[i];
    for (const std::size_t i : kept_source) sum += d2[i];
    const std::size_t kept = kept_target.size() + kept_source.size();
    if (pairs) {
      pairs->target.resize(3, Eigen::Index(kept));
      pairs->source.resize(3, Eigen::Index(kept));
      pairs->normal.resize(3, Eigen::Index(kept));
      Eigen::Index col = 0;
      for (const std::size_t i : kept_target) {
        pairs->target.col(col) = target_points_[i];
        pairs->normal.col(col) = normal[i];
        pairs->source.col(col++) = hit[i];
      }
      for (const std::size_t i : kept_source) {
        pairs->target.col(col) = hit[i];
        pairs->normal.col(col) = normal[i];
        pairs->source.col(col++) = source_points_[i - nt];
      }
    }
    return kept ? std::sqrt(sum / double(kept)) : 0;
  }

private:
  /// Indices in [begin, end) of the trim fraction with the smallest d2 (ties: lower index), ascending.
  std::vector<std::size_t> nearest(const std::vector<double>& d2, std::size_t begin, std::size_t end) const {
    std::vector<std::size_t> order(end - begin);
    std::iota(order.begin(), order.end(), begin);
    if (order.empty()) return order;
    const auto keep = std::max<std::size_t>(1, std::size_t(std::ceil(trim_ * double(order.size()))));
    std::nth_element(order.begin(), order.begin() + std::ptrdiff_t(keep - 1), order.end(),
                     [&](std::size_t a, std::size_t b) { return std::pair(d2[a], a) < std::pair(d2[b], b); });
    order.resize(keep);
    std::sort(order.begin(), order.end());
    return order;
  }

  SurfaceProxy source_, target_;
  Points source_points_, target_points_;
  double trim_;
};

struct Refined {
  Similarity similarity;
  double residual = 0;
  int iterations = 0;
};

/// Umeyama's similarity of the pairs (point to point).
std::optional<Similarity> point_to_point_step(const SymmetricDistance::Pairs& pairs) {
  const Eigen::Matrix4d t = Eigen::umeyama(pairs.target, pairs.source, true);
  const Eigen::Matrix3d sr = t.topLeftCorner<3, 3>();
  const double scale = portable::cbrt(sr.determinant());
  if (!(scale > 0) || !std::isfinite(scale)) return std::nullopt;
  return Similarity{sr / scale, scale, t.topRightCorner<3, 1>()};
}

/// One Gauss-Newton step of the point-to-plane distance from `current`: a small rotation w, a
/// relative scale change and a translation about the moved points' centroid, from the 7 x 7 normal
/// equations (summed in pair order).
std::optional<Similarity> point_to_plane_step(const SymmetricDistance::Pairs& pairs,
                                              const Similarity& current) {
  const Eigen::Index n = pairs.target.cols();
  if (n < 7) return std::nullopt;
  Eigen::Matrix3Xd moved(3, n);
  for (Eigen::Index i = 0; i < n; ++i) moved.col(i) = current.forward(pairs.target.col(i));
  const Eigen::Vector3d centre = moved.rowwise().mean();
  Eigen::Matrix<double, 7, 7> normal_matrix = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> rhs = Eigen::Matrix<double, 7, 1>::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d y = moved.col(i) - centre, nrm = pairs.normal.col(i);
    Eigen::Matrix<double, 7, 1> row;
    row << y.cross(nrm), nrm.dot(y), nrm;
    const double b = nrm.dot(pairs.source.col(i) - moved.col(i));
    normal_matrix.selfadjointView<Eigen::Lower>().rankUpdate(row);
    rhs += b * row;
  }
  const Eigen::LDLT<Eigen::Matrix<double, 7, 7>> ldlt(normal_matrix.selfadjointView<Eigen::Lower>());
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::Matrix<double, 7, 1> x = ldlt.solve(rhs);
  if (!x.allFinite() || x[3] <= -0.5) return std::nullopt;
  const Eigen::Vector3d w = x.head<3>();
  const Eigen::Matrix3d turn = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix()
                                            : Eigen::Matrix3d::Identity();
  const double grow = 1 + x[3];
  // y' = grow * turn * (y - centre) + centre + tau, y = current(q).
  Similarity next;
  next.rotation = turn * current.rotation;
  next.scale = grow * current.scale;
  next.translation = grow * (turn * (current.translation - centre)) + centre + x.tail<3>();
  return next;
}

/// Trimmed ICP from `start`: each round pairs the samples both ways and steps by the point-to-plane
/// similarity of the kept pairs, or by Umeyama's point-to-point one when that does not lower the
/// distance; stops when neither lowers it by a relative 1e-6. The best round is returned.
Refined refine(const SymmetricDistance& distance, const Similarity& start, int max_iterations) {
  Refined best{start, 0, 0};
  SymmetricDistance::Pairs pairs;
  best.residual = distance.evaluate(start, &pairs);
  for (int it = 0; it < max_iterations; ++it) {
    bool improved = false;
    for (const bool plane : {true, false}) {
      const std::optional<Similarity> next =
          plane ? point_to_plane_step(pairs, best.similarity) : point_to_point_step(pairs);
      if (!next) continue;
      SymmetricDistance::Pairs next_pairs;
      const double residual = distance.evaluate(*next, &next_pairs);
      if (residual < best.residual * (1 - 1e-6)) {
        best = {*next, residual, it + 1};
        pairs = std::move(next_pairs);
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  return best;
}

/// The 24 proper signed permutation matrices: permutations in lexicographic order, then signs
/// (bit k of the sign code negates column k), those with determinant +1.
std::vector<Eigen::Matrix3d> proper_axis_maps() {
  std::vector<Eigen::Matrix3d> maps;
  std::array<int, 3> perm{0, 1, 2};
  do {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      for (int k = 0; k < 3; ++k) m(perm[k], k) = (signs >> k & 1) ? -1.0 : 1.0;
      if (m.determinant() > 0) maps.push_back(m);
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return maps;
}

/// Eigenvectors of the covariance as columns (ascending eigenvalues), made a rotation.
Eigen::Matrix3d principal_axes(const Eigen::Matrix3d& covariance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  Eigen::Matrix3d axes = solver.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  return axes;
}

/// The nearest rotation (polar factor), against rounding drift.
Eigen::Matrix3d orthonormalized(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) = -u.col(2);
    r = u * svd.matrixV().transpose();
  }
  return r;
}

}  // namespace

Orientation Alignment::target_orientation(const Orientation& source) const {
  return Orientation::from_rotation(orthonormalized(source.rotation * rotation));
}

Alignment align_surfaces(const Mesh& source, const Mesh& target, const AlignmentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Alignment result;
  const SurfaceMoments ms = surface_moments(source), mt = surface_moments(target);
  const double diagonal = bounding_box_diagonal(source);
  if (!(ms.area > 0) || !(mt.area > 0) || !(diagonal > 0)) return result;

  // Candidates are scored and refined on sample clouds, the winner polished on the exact surfaces.
  const SurfaceSamples cloud_source = surface_samples_by_area(source, options.cloud_samples),
                       cloud_target = surface_samples_by_area(target, options.cloud_samples);
  const SymmetricDistance clouds(SurfaceProxy(cloud_source), SurfaceProxy(cloud_target), cloud_source.points,
                                 cloud_target.points, options.trim);

  // Candidate starts: DST's principal axes onto SRC's in every proper way, then the files' frame;
  // scale from the areas, centroid onto centroid.
  const Eigen::Matrix3d axes_source = principal_axes(ms.covariance),
                        axes_target = principal_axes(mt.covariance);
  std::vector<Similarity> starts;
  for (const Eigen::Matrix3d& m : proper_axis_maps())
    starts.push_back({axes_source * m * axes_target.transpose(), 1, Eigen::Vector3d::Zero()});
  starts.push_back({Eigen::Matrix3d::Identity(), 1, Eigen::Vector3d::Zero()});
  const double scale = std::sqrt(ms.area / mt.area);
  for (Similarity& s : starts) {
    s.scale = scale;
    s.translation = ms.centroid - scale * (s.rotation * mt.centroid);
  }

  std::vector<std::pair<double, std::size_t>> scored;
  for (std::size_t c = 0; c < starts.size(); ++c) scored.emplace_back(clouds.evaluate(starts[c], nullptr), c);
  std::sort(scored.begin(), scored.end());

  // A few rounds for each of the best starts and for the files' own frame; among those that fit
  // about as well as the best (a symmetric shape fits several ways), the one nearest the files'
  // frame; then that one to convergence.
  std::vector<std::size_t> tried;
  for (std::size_t k = 0; k < std::min(options.refined_candidates, scored.size()); ++k) tried.push_back(k);
  for (std::size_t k = tried.size(); k < scored.size(); ++k)
    if (scored[k].second == starts.size() - 1) tried.push_back(k);
  std::vector<Refined> refined;
  double least = 0;
  for (const std::size_t k : tried) {
    refined.push_back(refine(clouds, starts[scored[k].second], options.candidate_iterations));
    least = refined.size() == 1 ? refined.back().residual : std::min(least, refined.back().residual);
  }
  const double limit = least * (1 + options.equal_fit);
  std::size_t chosen = refined.size();
  double nearest_angle = 0;
  for (std::size_t i = 0; i < refined.size(); ++i) {
    if (refined[i].residual > limit) continue;
    const double angle = Eigen::AngleAxisd(orthonormalized(refined[i].similarity.rotation)).angle();
    if (chosen == refined.size() || angle < nearest_angle) chosen = i, nearest_angle = angle;
  }
  const Refined& best = refined[chosen];
  const std::size_t winner = tried[chosen];
  const Refined converged = refine(clouds, best.similarity, options.max_iterations);

  const TriangleTree3 source_tree(source), target_tree(target);
  const SurfaceSamples fine_source = surface_samples_by_area(source, options.final_samples),
                       fine_target = surface_samples_by_area(target, options.final_samples);
  const SymmetricDistance exact(SurfaceProxy(source, source_tree), SurfaceProxy(target, target_tree),
                                fine_source.points, fine_target.points, options.trim);
  const Refined polished = refine(exact, converged.similarity, options.final_iterations);
  result.rotation = orthonormalized(polished.similarity.rotation);
  result.scale = polished.similarity.scale;
  result.translation = polished.similarity.translation;
  result.residual = polished.residual / diagonal;
  result.coarse_residual = scored[winner].first / diagonal;
  result.candidate = int(scored[winner].second);
  result.iterations = best.iterations + converged.iterations + polished.iterations;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void apply_alignment(const Alignment& alignment, std::span<double> positions) {
  for (std::size_t i = 0; i + 2 < positions.size(); i += 3) {
    const Eigen::Vector3d p = alignment.apply({positions[i], positions[i + 1], positions[i + 2]});
    positions[i] = p.x(), positions[i + 1] = p.y(), positions[i + 2] = p.z();
  }
}

void apply_alignment(const Alignment& alignment, Mesh& mesh) {
  for (Index v = 0; v < mesh.num_vertices(); ++v) mesh.set_position(v, alignment.apply(mesh.position(v)));
}

}  // namespace genusmap
