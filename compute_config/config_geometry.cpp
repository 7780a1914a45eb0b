/* tapcell: the geometry of `compute configgroups`, free of LIGGGHTS. */

#include "config_geometry.h"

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

}  // namespace tapcell
