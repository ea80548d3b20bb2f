#include "procedural.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "errors.h"
#include "geometry.h"
#include "portable_math.h"
#include "weld.h"

namespace genusmap {

namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

template <class Body>
void parallel_for_each_index(Index n, const Body& body) {
  tbb::parallel_for(tbb::blocked_range<Index>(0, n), [&](const tbb::blocked_range<Index>& r) {
    for (Index i = r.begin(); i != r.end(); ++i) body(i);
  });
}

// ---- Sphere -------------------------------------------------------------------------------

constexpr int kMaxSphereSubdivisions = 10;

std::uint64_t edge_key(Index a, Index b) {
  return a < b ? (std::uint64_t{a} << 32 | b) : (std::uint64_t{b} << 32 | a);
}

// ---- Genus-g plate --------------------------------------------------------------------------
//
// The surface is the boundary of the set of points within distance kHalfThickness of a flat
// region D' in the plane z = 0: a rounded rectangle minus g disks. It consists of the flat top
// and bottom copies of D' and, along every boundary loop of D', a half-circle sweep (the hole
// walls and the outer rim); the pieces meet tangentially, so the surface is C1 everywhere.
//
// D' is a grid of rectangular tiles, one per hole plus a few solid ones. Each tile is meshed as an
// O-grid: four blocks of quads between an inner loop (the hole's rim, or for a solid tile the
// boundary of a small rectangular core grid) and the tile's sides, with rings graded
// geometrically from the inner spacing to the side spacing. Neighbouring tiles share their side
// vertices, so the construction is conforming by indexing alone, and every vertex lies exactly
// on the surface. Being structured, the triangle quality is bounded by construction (no slivers,
// valence at most 8 in practice) and the face count follows from a closed formula, which is
// what lets make_genus_surface() hit a requested count without trial meshing.
//
// Lengths below are in tile units; the result is bent gently about the y axis and then scaled to
// a largest extent of 2 and centred at the origin.

constexpr int kMaxGenus = 32;
constexpr Index kMinFacesPerHandle = 250;  // make_genus_surface() needs faces >= this * (genus + 1)
constexpr Index kMaxGenusFaces = 100'000'000;

constexpr double kTileHalfX = 0.55;  // wider than tall, so the longest extent is always along x
constexpr double kTileHalfY = 0.5;
constexpr double kHalfThickness = 0.12;
constexpr double kHoleRimRadius = 0.32;  // where a hole's wall meets the flat top; waist is 0.2
constexpr double kCornerRadius = 0.3;    // of the flat top's outer corners
constexpr double kCoreScale = 0.6;       // solid tile core size relative to the tile
// Holes are moved off the grid so that the holes of a row differ in height along y by at least
// 2 * kHoleShift / (cols - 1), and those of a column in x likewise: height functions on the
// fixture then have well-separated critical values.
constexpr double kHoleShift = 0.015;
constexpr double kBendRadius = 2.5;  // in half-lengths of the plate
// Mean distance from a rectangle's centre to its boundary over all directions, relative to the
// mean half side (4/pi * ln(1 + sqrt 2) for a square): the O-grid's mean radial length.
constexpr double kMeanRadialFactor = 1.12;

constexpr Index kMinSideSegments = 4;
constexpr Index kMinHoleRings = 2;
constexpr Index kMinSolidRings = 1;
constexpr Index kMinHalfCircleSegments = 3;

struct Cell {
  bool hole = false;
  Vec2 centre{0, 0};  ///< the hole's centre, or the tile's centre for a solid tile
  double radius = 0;  ///< the hole's rim radius in D'
};

/// The layout of D': tiles in a near-square grid, row 0 at -y, holes row-major with the empty
/// cells of the last row centred.
struct Plate {
  Index genus = 0, cols = 1, rows = 1;
  double half_x = 0, half_y = 0;  ///< half extents of D' (without the rim)
  std::vector<Cell> cells;        ///< rows * cols, row-major

  Vec2 tile_centre(Index c, Index r) const {
    return {-half_x + (2.0 * c + 1) * kTileHalfX, -half_y + (2.0 * r + 1) * kTileHalfY};
  }
};

/// Evenly spaced offsets in [-1, 1] for the n cells of a row (or column), permuted cyclically by
/// `shift` so that neighbouring rows do not repeat the same staircase.
double spread(Index i, Index n, Index shift) { return n < 2 ? 0.0 : 2.0 * ((i + shift) % n) / (n - 1) - 1.0; }

Plate make_plate(Index genus) {
  Plate plate;
  plate.genus = genus;
  while (plate.cols * plate.cols < genus) ++plate.cols;
  plate.rows = genus == 0 ? 1 : (genus + plate.cols - 1) / plate.cols;
  plate.half_x = plate.cols * kTileHalfX;
  plate.half_y = plate.rows * kTileHalfY;
  const Index empty = plate.cols * plate.rows - genus;
  plate.cells.resize(std::size_t(plate.cols) * plate.rows);
  for (Index r = 0; r < plate.rows; ++r) {
    for (Index c = 0; c < plate.cols; ++c) {
      Cell& cell = plate.cells[r * plate.cols + c];
      cell.centre = plate.tile_centre(c, r);
      const bool last_row = r + 1 == plate.rows;
      cell.hole = !last_row || (c >= empty / 2 && c < empty / 2 + plate.cols - empty);
      if (!cell.hole) continue;
      cell.centre += kHoleShift * Vec2(spread(r, plate.rows, 2 * c), spread(c, plate.cols, 2 * r));
      cell.radius = kHoleRimRadius;
    }
  }
  return plate;
}

/// Segment counts of the structured layout.
struct Resolution {
  Index nx = 0;             ///< segments along a tile's horizontal sides
  Index ny = 0;             ///< segments along a tile's vertical sides
  Index hole_rings = 0;     ///< quad rings between a hole's rim and its tile's sides
  Index solid_rings = 0;    ///< quad rings between a solid tile's core and its sides
  Index wall_segments = 0;  ///< segments of the half circle rounding a hole's wall
  Index rim_segments = 0;   ///< segments of the half circle rounding the outer rim
};

/// The same counts as real numbers, for calibrating against a target face count.
using Counts = std::array<double, 6>;

constexpr Counts kMinCounts = {kMinSideSegments, kMinSideSegments,       kMinHoleRings,
                               kMinSolidRings,   kMinHalfCircleSegments, kMinHalfCircleSegments};

double face_count(const Plate& plate, const Counts& n) {
  const double loop = 2 * (n[0] + n[1]);
  const double holes = plate.genus, solids = double(plate.cols * plate.rows) - plate.genus;
  const double top = holes * 2 * n[2] * loop + solids * (2 * n[3] * loop + 2 * n[0] * n[1]);
  const double perimeter = 2 * (plate.cols * n[0] + plate.rows * n[1]);
  return 2 * top + holes * 2 * n[4] * loop + 2 * n[5] * perimeter;
}

/// Counts that make cells roughly square for a side spacing h, clamped to the minimums.
Counts ideal_counts(double h) {
  const double nx = 2 * kTileHalfX / h, ny = 2 * kTileHalfY / h;
  const double loop = 2 * (nx + ny);
  const double side = 4 * (kTileHalfX + kTileHalfY) / loop;
  const double arc = 2 * kPi * kHoleRimRadius / loop;
  const double waist = 2 * kPi * (kHoleRimRadius - kHalfThickness) / loop;
  const double mean_half = (kTileHalfX + kTileHalfY) / 2;
  // Geometric grading from spacing a to b over a length L needs L * ln(b/a) / (b - a) rings.
  const double hole_radial = kMeanRadialFactor * mean_half - kHoleRimRadius;
  const double hole_rings = hole_radial * portable::log(side / arc) / (side - arc);
  const double solid_radial = kMeanRadialFactor * (1 - kCoreScale) * mean_half;
  const double solid_rings = solid_radial * portable::log(1 / kCoreScale) / (side * (1 - kCoreScale));
  const double wall = kPi * kHalfThickness / std::sqrt(arc * waist);
  const double rim = kPi * kHalfThickness / side;
  Counts n = {nx, ny, hole_rings, solid_rings, wall, rim};
  for (std::size_t i = 0; i < n.size(); ++i) n[i] = std::max(n[i], kMinCounts[i]);
  return n;
}

/// A resolution whose face count is within kCountSlack of `faces` (the closest one when none is):
/// the side spacing is calibrated on the continuous count formula, then every rounding of the six
/// counts is tried, and among those close enough the one nearest the ideal cell shapes wins.
Resolution choose_resolution(const Plate& plate, Index faces) {
  constexpr double kCountSlack = 0.03;
  double fine = 1e-5, coarse = 10.0;  // side spacings far beyond both ends of the range
  for (int it = 0; it < 200 && coarse / fine > 1 + 1e-12; ++it) {
    const double mid = std::sqrt(fine * coarse);
    (face_count(plate, ideal_counts(mid)) > faces ? fine : coarse) = mid;
  }
  const Counts ideal = ideal_counts(coarse);
  Resolution best;
  double best_error = std::numeric_limits<double>::infinity();
  double best_deviation = 0;
  for (unsigned mask = 0; mask < 64; ++mask) {
    Counts n;
    double deviation = 0;
    for (std::size_t i = 0; i < n.size(); ++i) {
      n[i] = std::max(kMinCounts[i], (mask >> i & 1) ? std::ceil(ideal[i]) : std::floor(ideal[i]));
      deviation = std::max(deviation, std::abs(portable::log(n[i] / ideal[i])));
    }
    // Errors inside the slack count as equal, so the shape decides between them.
    const double error = std::max(std::abs(face_count(plate, n) - faces) / faces, kCountSlack);
    if (error < best_error || (error == best_error && deviation < best_deviation)) {
      best_error = error;
      best_deviation = deviation;
      best = {Index(n[0]), Index(n[1]), Index(n[2]), Index(n[3]), Index(n[4]), Index(n[5])};
    }
  }
  return best;
}

/// Geometric spacing of ring parameters from 0 to 1 whose last step is `ratio` times the first.
std::vector<double> graded_parameters(Index rings, double ratio) {
  std::vector<double> s(rings + 1);
  const double q = rings > 1 ? portable::pow(ratio, 1.0 / (rings - 1)) : 1.0;
  for (Index j = 0; j <= rings; ++j)
    s[j] = std::abs(q - 1) < 1e-9 ? double(j) / rings
                                  : (portable::pow(q, j) - 1) / (portable::pow(q, rings) - 1);
  s[rings] = 1.0;
  return s;
}

/// Writes the two triangles of the quad a b c d (counter-clockwise seen from outside) to out[0..6),
/// split along the diagonal that keeps the smallest angle larger.
void emit_quad(std::span<const double> pos, Index a, Index b, Index c, Index d, Index* out) {
  const auto p = [&](Index v) { return Vec3(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]); };
  const Vec3 pa = p(a), pb = p(b), pc = p(c), pd = p(d);
  const auto max_cosine = [](const Vec3& u, const Vec3& v, const Vec3& w) {
    const Vec3 e0 = (v - u).normalized(), e1 = (w - v).normalized(), e2 = (u - w).normalized();
    return std::max({-e0.dot(e2), -e1.dot(e0), -e2.dot(e1)});
  };
  const double via_ac = std::max(max_cosine(pa, pb, pc), max_cosine(pa, pc, pd));
  const double via_bd = std::max(max_cosine(pa, pb, pd), max_cosine(pb, pc, pd));
  if (via_ac <= via_bd) {
    out[0] = a, out[1] = b, out[2] = c, out[3] = a, out[4] = c, out[5] = d;
  } else {
    out[0] = a, out[1] = b, out[2] = d, out[3] = b, out[4] = c, out[5] = d;
  }
}

/// One side of D' walked counter-clockwise: outward normal nu, direction tau, the side's line is
/// p . nu = depth, and it spans tau-coordinates [-extent, extent] before rounding.
struct Side {
  Vec2 nu, tau;
  double depth, extent, cell_length;
  Index cells;
};

/// Builds the vertex and triangle arrays of the plate. Numbering (all deterministic):
/// top sheet [lattice corners, horizontal side points, vertical side points, tile rings, solid
/// cores], then the bottom sheet in the same order, then the hole walls, then the outer rim.
class GenusSurfaceBuilder {
public:
  GenusSurfaceBuilder(const Plate& plate, const Resolution& res);
  Mesh build();

private:
  Index corner_id(Index c, Index r) const { return r * (cols_ + 1) + c; }
  /// i in 1..nx-1 along +x on horizontal line r, cell c.
  Index hside_id(Index r, Index c, Index i) const {
    return hside_base_ + (r * cols_ + c) * (nx_ - 1) + i - 1;
  }
  /// i in 1..ny-1 along +y on vertical line c, cell r.
  Index vside_id(Index c, Index r, Index i) const {
    return vside_base_ + (c * rows_ + r) * (ny_ - 1) + i - 1;
  }
  /// The tile's boundary loop, counter-clockwise from its lower-left corner.
  Index boundary_id(Index tile, Index l) const;
  Index ring_id(Index tile, Index j, Index l) const {
    return j == rings_[tile] ? boundary_id(tile, l % loop_) : ring_base_[tile] + j * loop_ + l % loop_;
  }
  /// Core grid vertex (i, j), 0 <= i <= nx, 0 <= j <= ny; its boundary is ring 0 of the tile.
  Index core_id(Index tile, Index i, Index j) const;
  Index wall_id(Index hole, Index j, Index l) const;
  Index rim_id(Index j, Index q) const;

  Vec2 position2(Index v) const { return {pos_[3 * v], pos_[3 * v + 1]}; }
  void set_position(Index v, const Vec2& p, double z) {
    pos_[3 * v] = p.x(), pos_[3 * v + 1] = p.y(), pos_[3 * v + 2] = z;
  }

  Side side(Index k) const;
  /// The lattice corner where cell side w of plate side k starts (sides walked counter-clockwise).
  Index outer_corner_id(Index k, Index w) const;
  /// Point q (1 .. n - 1, in walking order) of cell side w of plate side k.
  Index outer_side_id(Index k, Index w, Index q) const;
  void place_lattice();
  void place_outer_boundary();
  void place_tiles();
  void place_half_circle(Index first, const Vec2& p, const Vec2& n, Index segments, Index stride);
  void place_walls_and_rim();
  void emit_top_sheet();
  void emit_rest();
  void bend_and_normalise();

  const Plate& plate_;
  Index cols_, rows_, nx_, ny_, loop_, wall_k_, rim_k_;
  double t_ = kHalfThickness;
  Index hside_base_ = 0, vside_base_ = 0, top_vertices_ = 0, wall_base_ = 0, rim_base_ = 0;
  Index rim_loop_ = 0, num_vertices_ = 0;
  std::vector<Index> rings_, ring_base_, core_base_, hole_of_tile_, holes_, top_face_base_;
  Index top_faces_ = 0, wall_face_base_ = 0, rim_face_base_ = 0, num_faces_ = 0;
  std::vector<Index> rim_loop_ids_;
  std::vector<Vec2> rim_loop_normals_;
  std::vector<double> pos_;
  std::vector<Index> tri_;
};

GenusSurfaceBuilder::GenusSurfaceBuilder(const Plate& plate, const Resolution& res)
    : plate_(plate),
      cols_(plate.cols),
      rows_(plate.rows),
      nx_(res.nx),
      ny_(res.ny),
      loop_(2 * (res.nx + res.ny)),
      wall_k_(res.wall_segments),
      rim_k_(res.rim_segments) {
  const Index tiles = cols_ * rows_;
  hside_base_ = (cols_ + 1) * (rows_ + 1);
  vside_base_ = hside_base_ + (rows_ + 1) * cols_ * (nx_ - 1);
  Index next = vside_base_ + (cols_ + 1) * rows_ * (ny_ - 1);
  rings_.resize(tiles);
  ring_base_.resize(tiles);
  core_base_.assign(tiles, kInvalid);
  hole_of_tile_.assign(tiles, kInvalid);
  top_face_base_.resize(tiles + 1);
  for (Index t = 0; t < tiles; ++t) {
    const bool hole = plate.cells[t].hole;
    rings_[t] = hole ? res.hole_rings : res.solid_rings;
    ring_base_[t] = next;
    next += rings_[t] * loop_;
    top_face_base_[t + 1] = top_face_base_[t] + 2 * rings_[t] * loop_ + (hole ? 0 : 2 * nx_ * ny_);
    if (hole) {
      hole_of_tile_[t] = Index(holes_.size());
      holes_.push_back(t);
    }
  }
  for (Index t = 0; t < tiles; ++t) {
    if (plate.cells[t].hole) continue;
    core_base_[t] = next;
    next += (nx_ - 1) * (ny_ - 1);
  }
  top_vertices_ = next;
  wall_base_ = 2 * top_vertices_;
  rim_loop_ = 2 * (cols_ * nx_ + rows_ * ny_);
  rim_base_ = wall_base_ + Index(holes_.size()) * (wall_k_ - 1) * loop_;
  num_vertices_ = rim_base_ + (rim_k_ - 1) * rim_loop_;
  top_faces_ = top_face_base_[tiles];
  wall_face_base_ = 2 * top_faces_;
  rim_face_base_ = wall_face_base_ + Index(holes_.size()) * 2 * wall_k_ * loop_;
  num_faces_ = rim_face_base_ + 2 * rim_k_ * rim_loop_;
}

Index GenusSurfaceBuilder::boundary_id(Index tile, Index l) const {
  const Index c = tile % cols_, r = tile / cols_;
  if (l < nx_) return l == 0 ? corner_id(c, r) : hside_id(r, c, l);
  l -= nx_;
  if (l < ny_) return l == 0 ? corner_id(c + 1, r) : vside_id(c + 1, r, l);
  l -= ny_;
  if (l < nx_) return l == 0 ? corner_id(c + 1, r + 1) : hside_id(r + 1, c, nx_ - l);
  l -= nx_;
  return l == 0 ? corner_id(c, r + 1) : vside_id(c, r, ny_ - l);
}

Index GenusSurfaceBuilder::core_id(Index tile, Index i, Index j) const {
  if (j == 0 && i < nx_) return ring_id(tile, 0, i);
  if (i == nx_ && j < ny_) return ring_id(tile, 0, nx_ + j);
  if (j == ny_ && i > 0) return ring_id(tile, 0, nx_ + ny_ + (nx_ - i));
  if (i == 0) return ring_id(tile, 0, 2 * nx_ + ny_ + (ny_ - j));
  return core_base_[tile] + (j - 1) * (nx_ - 1) + (i - 1);
}

Index GenusSurfaceBuilder::wall_id(Index hole, Index j, Index l) const {
  l %= loop_;
  const Index top = ring_id(holes_[hole], 0, l);
  if (j == 0) return top;
  if (j == wall_k_) return top + top_vertices_;
  return wall_base_ + (hole * (wall_k_ - 1) + j - 1) * loop_ + l;
}

Index GenusSurfaceBuilder::rim_id(Index j, Index q) const {
  q %= rim_loop_;
  if (j == 0) return rim_loop_ids_[q];
  if (j == rim_k_) return rim_loop_ids_[q] + top_vertices_;
  return rim_base_ + (j - 1) * rim_loop_ + q;
}

Side GenusSurfaceBuilder::side(Index k) const {
  const double X = plate_.half_x, Y = plate_.half_y;
  switch (k) {
    case 0:
      return {{0, -1}, {1, 0}, Y, X, 2 * kTileHalfX, cols_};
    case 1:
      return {{1, 0}, {0, 1}, X, Y, 2 * kTileHalfY, rows_};
    case 2:
      return {{0, 1}, {-1, 0}, Y, X, 2 * kTileHalfX, cols_};
    default:
      return {{-1, 0}, {0, -1}, X, Y, 2 * kTileHalfY, rows_};
  }
}

Index GenusSurfaceBuilder::outer_corner_id(Index k, Index w) const {
  switch (k) {
    case 0:
      return corner_id(w, 0);
    case 1:
      return corner_id(cols_, w);
    case 2:
      return corner_id(cols_ - w, rows_);
    default:
      return corner_id(0, rows_ - w);
  }
}

Index GenusSurfaceBuilder::outer_side_id(Index k, Index w, Index q) const {
  switch (k) {
    case 0:
      return hside_id(0, w, q);
    case 1:
      return vside_id(cols_, w, q);
    case 2:
      return hside_id(rows_, cols_ - 1 - w, nx_ - q);
    default:
      return vside_id(0, rows_ - 1 - w, ny_ - q);
  }
}

void GenusSurfaceBuilder::place_lattice() {
  // Straight lattice positions everywhere; place_outer_boundary() then rounds the outer corners.
  for (Index r = 0; r <= rows_; ++r)
    for (Index c = 0; c <= cols_; ++c)
      set_position(corner_id(c, r), plate_.tile_centre(c, r) - Vec2(kTileHalfX, kTileHalfY), t_);
  for (Index r = 0; r <= rows_; ++r)
    for (Index c = 0; c < cols_; ++c)
      for (Index i = 1; i < nx_; ++i)
        set_position(hside_id(r, c, i), position2(corner_id(c, r)) + Vec2(2 * kTileHalfX * i / nx_, 0), t_);
  for (Index c = 0; c <= cols_; ++c)
    for (Index r = 0; r < rows_; ++r)
      for (Index i = 1; i < ny_; ++i)
        set_position(vside_id(c, r, i), position2(corner_id(c, r)) + Vec2(0, 2 * kTileHalfY * i / ny_), t_);
}

void GenusSurfaceBuilder::place_outer_boundary() {
  // The boundary of D' counter-clockwise, cell side by cell side. A cell side ending at a plate
  // corner follows the corner's quarter circle up to its midpoint (the tile's corner vertex), and
  // its points are spread evenly by arc length.
  rim_loop_ids_.clear();
  rim_loop_normals_.clear();
  const double rho = kCornerRadius;
  for (Index k = 0; k < 4; ++k) {
    const Side s = side(k);
    const Index n = k % 2 == 0 ? nx_ : ny_;
    const Vec2 start_centre = (s.depth - rho) * s.nu + (rho - s.extent) * s.tau;
    const Vec2 end_centre = (s.depth - rho) * s.nu + (s.extent - rho) * s.tau;
    for (Index w = 0; w < s.cells; ++w) {
      const bool round_start = w == 0, round_end = w + 1 == s.cells;
      const double u0 = -s.extent + w * s.cell_length, u1 = u0 + s.cell_length;
      const double arc = rho * kPi / 4;
      const double line_start = round_start ? rho - s.extent : u0;
      const double line_end = round_end ? s.extent - rho : u1;
      const double head = round_start ? arc : 0.0;
      const double line = line_end - line_start;
      const double length = head + line + (round_end ? arc : 0.0);

      const Index corner = outer_corner_id(k, w);
      if (round_start) {
        const Vec2 dir = (s.nu - s.tau).normalized();
        set_position(corner, start_centre + rho * dir, t_);
        rim_loop_normals_.push_back(dir);
      } else {
        rim_loop_normals_.push_back(s.nu);
      }
      rim_loop_ids_.push_back(corner);

      for (Index q = 1; q < n; ++q) {
        const double a = length * q / n;
        Vec2 p, normal;
        if (a < head) {
          const double angle = -kPi / 4 + a / rho;
          normal = portable::cos(angle) * s.nu + portable::sin(angle) * s.tau;
          p = start_centre + rho * normal;
        } else if (a <= head + line) {
          normal = s.nu;
          p = s.depth * s.nu + (line_start + (a - head)) * s.tau;
        } else {
          const double angle = (a - head - line) / rho;
          normal = portable::cos(angle) * s.nu + portable::sin(angle) * s.tau;
          p = end_centre + rho * normal;
        }
        const Index id = outer_side_id(k, w, q);
        set_position(id, p, t_);
        rim_loop_ids_.push_back(id);
        rim_loop_normals_.push_back(normal);
      }
    }
  }
  assert(rim_loop_ids_.size() == rim_loop_);
}

void GenusSurfaceBuilder::place_tiles() {
  parallel_for_each_index(cols_ * rows_, [&](Index tile) {
    const Cell& cell = plate_.cells[tile];
    const Index first[5] = {0, nx_, nx_ + ny_, 2 * nx_ + ny_, loop_};
    std::vector<Vec2> inner(loop_), outer(loop_);
    for (Index l = 0; l < loop_; ++l) outer[l] = position2(boundary_id(tile, l));
    double ratio;
    if (cell.hole) {
      // Each block's stretch of the rim spans the directions of its two tile corners.
      double angle[5];
      for (Index b = 0; b < 4; ++b) {
        const Vec2 d = outer[first[b]] - cell.centre;
        angle[b] = portable::atan2(d.y(), d.x());
      }
      angle[4] = angle[0] + 2 * kPi;
      for (Index b = 0; b < 4; ++b)
        for (Index l = first[b]; l < first[b + 1]; ++l) {
          const double a =
              angle[b] + (angle[b + 1] - angle[b]) * double(l - first[b]) / double(first[b + 1] - first[b]);
          inner[l] = cell.centre + cell.radius * Vec2(portable::cos(a), portable::sin(a));
        }
      ratio = 4 * (kTileHalfX + kTileHalfY) / (2 * kPi * cell.radius);
    } else {
      const Vec2 h(kTileHalfX * kCoreScale, kTileHalfY * kCoreScale);
      for (Index l = 0; l < loop_; ++l) {
        Vec2 u;
        if (l < first[1])
          u = {-1 + 2.0 * l / nx_, -1};
        else if (l < first[2])
          u = {1, -1 + 2.0 * (l - first[1]) / ny_};
        else if (l < first[3])
          u = {1 - 2.0 * (l - first[2]) / nx_, 1};
        else
          u = {-1, 1 - 2.0 * (l - first[3]) / ny_};
        inner[l] = cell.centre + u.cwiseProduct(h);
      }
      ratio = 1 / kCoreScale;
      for (Index j = 1; j < ny_; ++j)
        for (Index i = 1; i < nx_; ++i)
          set_position(core_id(tile, i, j),
                       cell.centre + Vec2(-1 + 2.0 * i / nx_, -1 + 2.0 * j / ny_).cwiseProduct(h), t_);
    }
    const std::vector<double> s = graded_parameters(rings_[tile], ratio);
    for (Index j = 0; j < rings_[tile]; ++j)
      for (Index l = 0; l < loop_; ++l)
        set_position(ring_id(tile, j, l), (1 - s[j]) * inner[l] + s[j] * outer[l], t_);
  });
}

void GenusSurfaceBuilder::place_half_circle(Index first, const Vec2& p, const Vec2& n, Index segments,
                                            Index stride) {
  for (Index j = 1; j < segments; ++j) {
    const double angle = kPi / 2 - kPi * j / segments;
    set_position(first + (j - 1) * stride, p + t_ * portable::cos(angle) * n, t_ * portable::sin(angle));
  }
}

void GenusSurfaceBuilder::place_walls_and_rim() {
  const Index holes = Index(holes_.size());
  parallel_for_each_index(holes * loop_, [&](Index k) {
    const Index hole = k / loop_, l = k % loop_;
    const Vec2 p = position2(wall_id(hole, 0, l));
    const Vec2 n = (plate_.cells[holes_[hole]].centre - p).normalized();
    place_half_circle(wall_id(hole, 1, l), p, n, wall_k_, loop_);
  });
  parallel_for_each_index(rim_loop_, [&](Index q) {
    place_half_circle(rim_base_ + q, position2(rim_loop_ids_[q]), rim_loop_normals_[q], rim_k_, rim_loop_);
  });
}

void GenusSurfaceBuilder::emit_top_sheet() {
  parallel_for_each_index(cols_ * rows_, [&](Index tile) {
    Index* out = tri_.data() + 3 * std::size_t(top_face_base_[tile]);
    // Ring quads run outward from ring j to j + 1; (j, l) -> (j + 1, l) -> (j + 1, l + 1) is
    // counter-clockwise seen from +z.
    for (Index j = 0; j < rings_[tile]; ++j)
      for (Index l = 0; l < loop_; ++l, out += 6)
        emit_quad(pos_, ring_id(tile, j, l), ring_id(tile, j + 1, l), ring_id(tile, j + 1, l + 1),
                  ring_id(tile, j, l + 1), out);
    if (!plate_.cells[tile].hole)
      for (Index j = 0; j < ny_; ++j)
        for (Index i = 0; i < nx_; ++i, out += 6)
          emit_quad(pos_, core_id(tile, i, j), core_id(tile, i + 1, j), core_id(tile, i + 1, j + 1),
                    core_id(tile, i, j + 1), out);
    assert(out == tri_.data() + 3 * std::size_t(top_face_base_[tile + 1]));
  });
}

void GenusSurfaceBuilder::emit_rest() {
  // The bottom sheet mirrors the top one, so its faces turn the other way.
  parallel_for_each_index(top_faces_, [&](Index f) {
    const Index* in = tri_.data() + 3 * std::size_t(f);
    Index* out = tri_.data() + 3 * (std::size_t(top_faces_) + f);
    out[0] = in[0] + top_vertices_, out[1] = in[2] + top_vertices_, out[2] = in[1] + top_vertices_;
  });
  // A hole's rim loop runs counter-clockwise around it and the wall goes down from j = 0, which
  // makes (j, l) -> (j, l + 1) -> (j + 1, l + 1) face into the hole, i.e. outward.
  const Index holes = Index(holes_.size());
  parallel_for_each_index(holes * wall_k_, [&](Index k) {
    const Index hole = k / wall_k_, j = k % wall_k_;
    Index* out = tri_.data() + 3 * (std::size_t(wall_face_base_) + 2 * std::size_t(k) * loop_);
    for (Index l = 0; l < loop_; ++l, out += 6)
      emit_quad(pos_, wall_id(hole, j, l), wall_id(hole, j, l + 1), wall_id(hole, j + 1, l + 1),
                wall_id(hole, j + 1, l), out);
  });
  // The outer loop also runs counter-clockwise, but the outside is on its other side.
  parallel_for_each_index(rim_k_, [&](Index j) {
    Index* out = tri_.data() + 3 * (std::size_t(rim_face_base_) + 2 * std::size_t(j) * rim_loop_);
    for (Index q = 0; q < rim_loop_; ++q, out += 6)
      emit_quad(pos_, rim_id(j, q), rim_id(j + 1, q), rim_id(j + 1, q + 1), rim_id(j, q + 1), out);
  });
}

void GenusSurfaceBuilder::bend_and_normalise() {
  // Roll the plate onto a cylinder about an axis parallel to y above it: isometric on the
  // mid-surface and orientation-preserving (Jacobian (R - z) / R > 0), so triangles keep their
  // shape while the surface stops being flat.
  const double radius = kBendRadius * (plate_.half_x + t_);
  parallel_for_each_index(num_vertices_, [&](Index v) {
    const double x = pos_[3 * v], z = pos_[3 * v + 2];
    pos_[3 * v] = (radius - z) * portable::sin(x / radius);
    pos_[3 * v + 2] = radius - (radius - z) * portable::cos(x / radius);
  });
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Index v = 0; v < num_vertices_; ++v) {
    const Vec3 p(pos_[3 * v], pos_[3 * v + 1], pos_[3 * v + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 centre = (lo + hi) / 2;
  const double scale = 2 / (hi - lo).maxCoeff();
  parallel_for_each_index(num_vertices_, [&](Index v) {
    for (int k = 0; k < 3; ++k) pos_[3 * v + k] = (pos_[3 * v + k] - centre[k]) * scale;
  });
}

Mesh GenusSurfaceBuilder::build() {
  pos_.assign(3 * std::size_t(num_vertices_), 0.0);
  tri_.assign(3 * std::size_t(num_faces_), kInvalid);
  place_lattice();
  place_outer_boundary();
  place_tiles();
  parallel_for_each_index(top_vertices_,
                          [&](Index v) { set_position(v + top_vertices_, position2(v), -t_); });
  place_walls_and_rim();
  emit_top_sheet();
  emit_rest();
  bend_and_normalise();
  return Mesh(pos_, tri_);
}

}  // namespace

Mesh make_sphere(int subdivisions) {
  if (subdivisions < 0 || subdivisions > kMaxSphereSubdivisions)
    throw InvalidInput("make_sphere: subdivisions must be between 0 and " +
                       std::to_string(kMaxSphereSubdivisions) + " (got " + std::to_string(subdivisions) +
                       ")");
  const double p = (1 + std::sqrt(5.0)) / 2;
  std::vector<double> pos = {-1, p,  0,  1, p, 0,  -1, -p, 0,  1, -p, 0, 0,  -1, p,  0,  1, p,
                             0,  -1, -p, 0, 1, -p, p,  0,  -1, p, 0,  1, -p, 0,  -1, -p, 0, 1};
  const double norm = std::sqrt(1 + p * p);
  for (double& c : pos) c /= norm;
  std::vector<Index> tri = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                            4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                            6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int level = 0; level < subdivisions; ++level) {
    const Index nv = Index(pos.size() / 3), nc = Index(tri.size());
    // On a closed, consistently oriented mesh every edge has exactly one half-edge a -> b with
    // a < b; midpoints are numbered in sorted edge order.
    std::vector<std::uint64_t> edges;
    edges.reserve(nc / 2);
    for (Index c = 0; c < nc; ++c)
      if (tri[c] < tri[Mesh::next(c)]) edges.push_back(edge_key(tri[c], tri[Mesh::next(c)]));
    std::sort(edges.begin(), edges.end());
    pos.resize(3 * (std::size_t(nv) + edges.size()));
    parallel_for_each_index(Index(edges.size()), [&](Index e) {
      const Index a = Index(edges[e] >> 32), b = Index(edges[e] & 0xFFFFFFFFu);
      const Vec3 m = (Vec3(pos[3 * a], pos[3 * a + 1], pos[3 * a + 2]) +
                      Vec3(pos[3 * b], pos[3 * b + 1], pos[3 * b + 2]))
                         .normalized();
      for (int k = 0; k < 3; ++k) pos[3 * (std::size_t(nv) + e) + k] = m[k];
    });
    const auto midpoint = [&](Index a, Index b) {
      const auto it = std::lower_bound(edges.begin(), edges.end(), edge_key(a, b));
      return nv + Index(it - edges.begin());
    };
    std::vector<Index> finer(4 * std::size_t(nc));
    parallel_for_each_index(nc / 3, [&](Index f) {
      const Index a = tri[3 * f], b = tri[3 * f + 1], c = tri[3 * f + 2];
      const Index ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      const Index children[12] = {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca};
      std::copy(children, children + 12, finer.begin() + 12 * std::size_t(f));
    });
    tri.swap(finer);
  }
  return Mesh(pos, tri);
}

Mesh make_torus(double R, double r, Index nu, Index nv) {
  if (nu < 3 || nv < 3)
    throw InvalidInput("make_torus: nu and nv must be at least 3 (got " + std::to_string(nu) + " x " +
                       std::to_string(nv) + ")");
  if (!(r > 0) || !(R > r) || !std::isfinite(R))
    throw InvalidInput("make_torus: radii must satisfy R > r > 0 (got R = " + std::to_string(R) +
                       ", r = " + std::to_string(r) + ")");
  if (6 * std::uint64_t{nu} * nv >= kInvalid)
    throw InvalidInput("make_torus: " + std::to_string(nu) + " x " + std::to_string(nv) +
                       " quads exceed the 32-bit index range");
  const Index n = nu * nv;
  std::vector<double> pos(3 * std::size_t(n));
  std::vector<Index> tri(6 * std::size_t(n));
  parallel_for_each_index(nu, [&](Index i) {
    const double u = 2 * kPi * i / nu;
    const Index i1 = (i + 1) % nu;
    for (Index j = 0; j < nv; ++j) {
      const double v = 2 * kPi * j / nv;
      const std::size_t k = std::size_t(i) * nv + j;
      pos[3 * k] = (R + r * portable::cos(v)) * portable::cos(u);
      pos[3 * k + 1] = (R + r * portable::cos(v)) * portable::sin(u);
      pos[3 * k + 2] = r * portable::sin(v);
      // d/du x d/dv points outward, so (u, v) counter-clockwise is counter-clockwise outside.
      const Index j1 = (j + 1) % nv;
      const Index a = i * nv + j, b = i1 * nv + j, c = i1 * nv + j1, d = i * nv + j1;
      const Index quad[6] = {a, b, c, a, c, d};
      std::copy(quad, quad + 6, tri.begin() + 6 * k);
    }
  });
  return Mesh(pos, tri);
}

Mesh make_genus_surface(int genus, Index faces) {
  if (genus < 0 || genus > kMaxGenus)
    throw InvalidInput("make_genus_surface: genus must be between 0 and " + std::to_string(kMaxGenus) +
                       " (got " + std::to_string(genus) + ")");
  const Index minimum = kMinFacesPerHandle * Index(genus + 1);
  if (faces < minimum)
    throw InvalidInput("make_genus_surface: a genus-" + std::to_string(genus) + " surface needs at least " +
                       std::to_string(minimum) + " faces (got " + std::to_string(faces) + ")");
  if (faces > kMaxGenusFaces)
    throw InvalidInput("make_genus_surface: at most " + std::to_string(kMaxGenusFaces) + " faces (got " +
                       std::to_string(faces) + ")");
  const Plate plate = make_plate(Index(genus));
  const Resolution res = choose_resolution(plate, faces);
  GenusSurfaceBuilder builder(plate, res);
  return builder.build();
}

SurfaceAttributes box_projected_attributes(const Mesh& mesh, bool colors) {
  Eigen::Vector3d lo = mesh.position(0), hi = lo;
  for (Index v = 1; v < mesh.num_vertices(); ++v) {
    lo = lo.cwiseMin(mesh.position(v));
    hi = hi.cwiseMax(mesh.position(v));
  }
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-300));
  SurfaceAttributes out;
  const Index nf = mesh.num_faces();
  out.corner_positions.resize(9 * std::size_t(nf));
  out.uv[0].resize(6 * std::size_t(nf));
  if (colors) out.color.resize(12 * std::size_t(nf));
  for (Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                          c = mesh.position(mesh.vertex(3 * f + 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(n[k]) > std::abs(n[axis])) axis = k;
    const int slot = 2 * axis + (n[axis] < 0 ? 1 : 0);
    const int column = slot % 3, row = slot / 3;  // the slot's place in the 3 x 2 atlas
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    for (int k = 0; k < 3; ++k) {
      const Index v = mesh.vertex(3 * f + k);
      const Eigen::Vector3d p = mesh.position(v);
      const std::size_t corner = 3 * std::size_t(f) + k;
      for (int d = 0; d < 3; ++d) out.corner_positions[3 * corner + d] = p[d];
      const Eigen::Vector3d s = (p - lo).cwiseQuotient(extent);
      out.uv[0][2 * corner] = (column + 0.02 + 0.96 * s[i]) / 3;
      out.uv[0][2 * corner + 1] = (row + 0.02 + 0.96 * s[j]) / 2;
      if (colors) {
        for (int d = 0; d < 3; ++d) out.color[4 * corner + d] = std::clamp(s[d], 0.0, 1.0);
        out.color[4 * corner + 3] = 1;
      }
    }
  }
  return out;
}

Mesh cut_holes(const Mesh& mesh, int holes, double radius) {
  if (holes < 0 || holes > 6) throw InvalidInput("holes must be 0 to 6, not " + std::to_string(holes));
  if (!(radius > 0 && radius <= 0.25)) throw InvalidInput("hole radius must be in (0, 0.25]");
  const Index nv = mesh.num_vertices(), nf = mesh.num_faces();
  const double reach = radius * bounding_box_diagonal(mesh);
  std::vector<char> removed(nf, 0);
  for (int k = 0; k < holes; ++k) {
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
    direction[k / 2] = k % 2 == 0 ? 1.0 : -1.0;
    Index centre = 0;
    for (Index v = 1; v < nv; ++v)
      if (mesh.position(v).dot(direction) > mesh.position(centre).dot(direction)) centre = v;
    for (Index f = 0; f < nf; ++f) {
      const Eigen::Vector3d c = (mesh.position(mesh.vertex(3 * f)) + mesh.position(mesh.vertex(3 * f + 1)) +
                                 mesh.position(mesh.vertex(3 * f + 2))) /
                                3;
      if ((c - mesh.position(centre)).norm() < reach) removed[f] = 1;
    }
  }
  // A rim vertex with more than two boundary edges joins two fans: take its faces out too, until
  // none is left (each round only removes faces, so this ends).
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<std::uint64_t> edges;
    for (Index f = 0; f < nf; ++f)
      if (!removed[f])
        for (int k = 0; k < 3; ++k) {
          const Index a = mesh.vertex(3 * f + k), b = mesh.vertex(3 * f + (k + 1) % 3);
          edges.push_back(a < b ? (std::uint64_t{a} << 32 | b) : (std::uint64_t{b} << 32 | a));
        }
    std::sort(edges.begin(), edges.end());
    std::vector<Index> boundary_edges(nv, 0);
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i;
      while (j < edges.size() && edges[j] == edges[i]) ++j;
      if (j - i == 1) {
        ++boundary_edges[edges[i] >> 32];
        ++boundary_edges[edges[i] & 0xffffffffu];
      }
      i = j;
    }
    for (Index f = 0; f < nf; ++f)
      if (!removed[f])
        for (int k = 0; k < 3; ++k)
          if (boundary_edges[mesh.vertex(3 * f + k)] > 2) {
            removed[f] = 1;
            changed = true;
            break;
          }
  }
  std::vector<double> positions;
  positions.reserve(3 * std::size_t(nv));
  for (Index v = 0; v < nv; ++v) positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
  std::vector<Index> triangles;
  for (Index f = 0; f < nf; ++f)
    if (!removed[f])
      triangles.insert(triangles.end(), {mesh.vertex(3 * f), mesh.vertex(3 * f + 1), mesh.vertex(3 * f + 2)});
  remove_unreferenced_vertices(positions, triangles);
  return Mesh(positions, triangles);
}

Mesh add_parts(const Mesh& mesh, int parts) {
  if (parts < 1 || parts > 8)
    throw InvalidInput("add_parts: parts must be between 1 and 8 (got " + std::to_string(parts) + ")");
  if (mesh.num_vertices() == 0) throw InvalidInput("add_parts: the mesh has no vertex");
  Eigen::Vector3d lo = mesh.position(0), hi = lo;
  for (Index v = 1; v < mesh.num_vertices(); ++v) {
    lo = lo.cwiseMin(mesh.position(v));
    hi = hi.cwiseMax(mesh.position(v));
  }
  const double extent = (hi - lo).maxCoeff();
  std::vector<double> positions;
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
  std::vector<Index> triangles(mesh.triangles().begin(), mesh.triangles().end());
  // The level whose 20 * 4^level faces is nearest 4% of the mesh's, by the ratio.
  int level = 2;
  const double wanted = 0.04 * double(mesh.num_faces());
  while (level < 6 && std::abs(portable::log(20.0 * double(1 << (2 * (level + 1))) / wanted)) <
                          std::abs(portable::log(20.0 * double(1 << (2 * level)) / wanted)))
    ++level;
  const Mesh sphere = make_sphere(level);
  const int spheres = parts - 1;
  for (int k = 0; k < spheres; ++k) {
    const double radius = (0.08 + 0.03 * k) * extent;
    const double along = spheres == 1 ? 0.5 : 0.25 + 0.5 * double(k) / double(spheres - 1);
    const Eigen::Vector3d centre(lo.x() + along * (hi.x() - lo.x()), hi.y() + 1.5 * radius,
                                 0.5 * (lo.z() + hi.z()));
    const Index offset = Index(positions.size() / 3);
    for (Index v = 0; v < sphere.num_vertices(); ++v) {
      const Eigen::Vector3d p = centre + radius * sphere.position(v);
      positions.insert(positions.end(), {p.x(), p.y(), p.z()});
    }
    for (const Index v : sphere.triangles()) triangles.push_back(offset + v);
  }
  return Mesh(positions, triangles);
}

}  // namespace genusmap
