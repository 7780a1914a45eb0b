/* tapcell: the geometry of `compute configgroups`, free of LIGGGHTS. */

#include "config_geometry.h"

#include <algorithm>

#include <cmath>

namespace tapcell {

namespace {

// Rings of configurations 1..13 as in the table in config_geometry.h, with the
// project's group of each (1..5 = a..e).
const char *const kRings[13] = {"OOOOOO", "SOOOOO", "SSOOOO", "SOSOOO", "SOOSOO",
                                "SSSOOO", "SSOSOO", "SOSOSO", "SSSSOO", "SSSOSO",
                                "SSOSSO", "SSSSSO", "SSSSSS"};
const int kGroups[13] = {5, 3, 3, 1, 1, 3, 2, 2, 4, 4, 4, 5, 5};

int code_of_ring(const char *ring)
{
  int code = 0;
  for (int k = 0; k < 6; ++k)
    if (ring[k] == 'S') code |= 1 << k;
  return code;
}

struct RingTable {
  int configuration[64];
  RingTable()
  {
    for (int code = 0; code < 64; ++code) {
      configuration[code] = 0;
      for (int c = 0; c < 13; ++c)
        if (canonical_ring(code_of_ring(kRings[c])) == canonical_ring(code))
          configuration[code] = c + 1;
    }
  }
};

}  // namespace

int canonical_ring(int code)
{
  int best = 64;
  for (int mirror = 0; mirror < 2; ++mirror) {
    for (int shift = 0; shift < 6; ++shift) {
      int value = 0;
      for (int k = 0; k < 6; ++k) {
        int source = mirror ? (6 - k) % 6 : k;
        source = (source + shift) % 6;
        if (code & (1 << source)) value |= 1 << k;
      }
      if (value < best) best = value;
    }
  }
  return best;
}

int configuration_of_ring(int code)
{
  static const RingTable table;
  return (code >= 0 && code < 64) ? table.configuration[code] : 0;
}

int group_of_configuration(int configuration)
{
  return (configuration >= 1 && configuration <= 13) ? kGroups[configuration - 1] : 0;
}

double wrap_into_cell(double x, double lo, double period)
{
  return lo + std::fmod(std::fmod(x - lo, period) + period, period);
}

namespace {

struct Vertex {
  Point2 p;
  int edge_label;  // the constraint that bounds the edge from this vertex to the next
};

// Clips a convex polygon with the half-plane n.q <= c; the new edge gets `label`.
std::vector<Vertex> clip(const std::vector<Vertex> &poly, double nx, double nz, double c,
                         int label)
{
  std::vector<Vertex> out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vertex &a = poly[i];
    const Vertex &b = poly[(i + 1) % n];
    const double da = nx * a.p.x + nz * a.p.z - c;
    const double db = nx * b.p.x + nz * b.p.z - c;
    if (da <= 0.0) out.push_back(a);
    if ((da <= 0.0) != (db <= 0.0)) {
      const double t = da / (da - db);
      Vertex cut;
      cut.p.x = a.p.x + t * (b.p.x - a.p.x);
      cut.p.z = a.p.z + t * (b.p.z - a.p.z);
      // Leaving the half-plane, the edge onwards runs along the new constraint;
      // entering it, the edge onwards keeps the old edge's label.
      cut.edge_label = da <= 0.0 ? label : a.edge_label;
      out.push_back(cut);
    }
  }
  return out;
}

}  // namespace

VoronoiCell voronoi_cell(const std::vector<Point2> &candidates, double reach, double min_edge)
{
  std::vector<Vertex> poly = {{{-reach, -reach}, -1},
                              {{reach, -reach}, -1},
                              {{reach, reach}, -1},
                              {{-reach, reach}, -1}};
  for (size_t j = 0; j < candidates.size(); ++j) {
    const Point2 &q = candidates[j];
    const double c = 0.5 * (q.x * q.x + q.z * q.z);
    if (c == 0.0) continue;  // a coincident point has no bisector
    poly = clip(poly, q.x, q.z, c, static_cast<int>(j));
    if (poly.empty()) break;
  }
  VoronoiCell cell;
  if (poly.size() < 3) return cell;
  double area = 0.0, farthest = 0.0;
  bool box_left = false;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Point2 &a = poly[i].p;
    const Point2 &b = poly[(i + 1) % poly.size()].p;
    area += a.x * b.z - b.x * a.z;
    farthest = std::fmax(farthest, std::hypot(a.x, a.z));
    const int label = poly[i].edge_label;
    if (label < 0) {
      box_left = true;
    } else if (std::hypot(b.x - a.x, b.z - a.z) > min_edge) {
      if (cell.neighbours.empty() || cell.neighbours.back() != label)
        cell.neighbours.push_back(label);
    }
  }
  if (cell.neighbours.size() > 1 && cell.neighbours.front() == cell.neighbours.back())
    cell.neighbours.pop_back();
  cell.area = 0.5 * std::fabs(area);
  cell.closed = !box_left && 2.0 * farthest <= reach;
  return cell;
}

int classify(int side, const std::vector<int> &sides)
{
  if (sides.size() != 6) return 0;
  int code = 0;
  for (int k = 0; k < 6; ++k)
    if (sides[k] == side) code |= 1 << k;
  return configuration_of_ring(code);
}

CandidateFinder::CandidateFinder(const std::vector<Point2> &positions,
                                 const std::vector<int> &tags, double reach)
    : positions_(positions), tags_(tags), reach_(reach), xmin_(0.0), zmin_(0.0), nbx_(1),
      nbz_(1)
{
  const int n = static_cast<int>(positions.size());
  double xmax = 0.0, zmax = 0.0;
  for (int i = 0; i < n; ++i) {
    if (i == 0 || positions[i].x < xmin_) xmin_ = positions[i].x;
    if (i == 0 || positions[i].z < zmin_) zmin_ = positions[i].z;
    if (i == 0 || positions[i].x > xmax) xmax = positions[i].x;
    if (i == 0 || positions[i].z > zmax) zmax = positions[i].z;
  }
  nbx_ = std::max(1, static_cast<int>((xmax - xmin_) / reach) + 1);
  nbz_ = std::max(1, static_cast<int>((zmax - zmin_) / reach) + 1);
  head_.assign(static_cast<size_t>(nbx_) * nbz_, -1);
  next_.assign(n, -1);
  bin_of_.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    const int bx = std::min(nbx_ - 1, static_cast<int>((positions[i].x - xmin_) / reach));
    const int bz = std::min(nbz_ - 1, static_cast<int>((positions[i].z - zmin_) / reach));
    bin_of_[i] = bx * nbz_ + bz;
    next_[i] = head_[bin_of_[i]];
    head_[bin_of_[i]] = i;
  }
}

void CandidateFinder::find(int centre, std::vector<Candidate> &out) const
{
  out.clear();
  const Point2 &c = positions_[centre];
  const double reach2 = reach_ * reach_;
  const int bx = bin_of_[centre] / nbz_, bz = bin_of_[centre] % nbz_;
  for (int ix = std::max(0, bx - 1); ix <= std::min(nbx_ - 1, bx + 1); ++ix)
    for (int iz = std::max(0, bz - 1); iz <= std::min(nbz_ - 1, bz + 1); ++iz)
      for (int j = head_[ix * nbz_ + iz]; j >= 0; j = next_[j]) {
        if (j == centre) continue;
        const double dx = positions_[j].x - c.x, dz = positions_[j].z - c.z;
        if (dx * dx + dz * dz < reach2) out.push_back({tags_[j], dx, dz, j});
      }
  std::sort(out.begin(), out.end(), [](const Candidate &a, const Candidate &b) {
    if (a.tag != b.tag) return a.tag < b.tag;
    if (a.dx != b.dx) return a.dx < b.dx;
    return a.dz < b.dz;
  });
}

}  // namespace tapcell
