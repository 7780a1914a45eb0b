/* tapcell: the stepped rear wall mesh (see stepped_wall.h). */

#include "stepped_wall.h"

#include <math.h>
#include <stdio.h>

#include <algorithm>
#include <sstream>

namespace tapcell {

namespace {

std::string text_of(double value)
{
  std::ostringstream out;
  out << value;
  return out.str();
}

Vertex minus(const Vertex &a, const Vertex &b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

Vertex cross(const Vertex &a, const Vertex &b)
{
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

double norm(const Vertex &a) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// n + 1 nodes from a to b; the last one is b itself.
std::vector<double> nodes(double a, double b, int n)
{
  std::vector<double> out(n + 1);
  const double step = (b - a) / n;
  for (int k = 0; k < n; ++k) out[k] = a + k * step;
  out[n] = b;
  return out;
}

}  // namespace

void check_stepped_wall(const SteppedWall &wall)
{
  const char *names[3] = {"length", "height", "dp"};
  const double values[3] = {wall.length, wall.height, wall.dp};
  for (int k = 0; k < 3; ++k)
    if (!(values[k] > 0.0) || !std::isfinite(values[k]))
      throw ArgumentError(std::string(names[k]) + " must be > 0, got " + text_of(values[k]));
  if (!(wall.delta_mid > 0.0 && wall.delta_mid < kDeltaMax))
    throw ArgumentError("delta1 must satisfy 0 < delta1 < " + text_of(kDeltaMax) + ", got " +
                        text_of(wall.delta_mid));
  if (!(wall.delta_out > 0.0 && wall.delta_out < kDeltaMax))
    throw ArgumentError("delta2 must satisfy 0 < delta2 < " + text_of(kDeltaMax) + ", got " +
                        text_of(wall.delta_out));
  if (!(wall.delta_mid < wall.delta_out))
    throw ArgumentError("delta1 (" + text_of(wall.delta_mid) + ") must be smaller than delta2 (" +
                        text_of(wall.delta_out) + "): the narrow half is the middle one");
}

std::vector<Triangle> stepped_wall_triangles(const SteppedWall &wall, double max_aspect)
{
  check_stepped_wall(wall);
  const double y_mid = (1.0 + wall.delta_mid) * wall.dp;
  const double y_out = (1.0 + wall.delta_out) * wall.dp;
  const double dz_target = std::min(wall.dp, max_aspect * (y_out - y_mid));
  const int nz = std::max(1, static_cast<int>(ceil(wall.height / dz_target)));
  const std::vector<double> z = nodes(0.0, wall.height, nz);
  const double x0 = 0.25 * wall.length, x1 = 0.75 * wall.length;
  // Columns of the narrow face about as wide as they are tall (times a few).
  const int nx = std::max(1, static_cast<int>(ceil((x1 - x0) / (4.0 * wall.height / nz))));
  const std::vector<double> x = nodes(x0, x1, nx);

  // Node coordinates as given, never recomputed, so that shared edges match exactly.
  std::vector<Triangle> triangles;
  auto quad = [&triangles](const Vertex &p00, const Vertex &p10, const Vertex &p11,
                           const Vertex &p01) {
    triangles.push_back({p00, p10, p11});
    triangles.push_back({p00, p11, p01});
  };
  for (int k = 0; k < nz; ++k) {
    const double za = z[k], zb = z[k + 1];
    for (int i = 0; i < nx; ++i)
      quad({x[i], y_mid, za}, {x[i + 1], y_mid, za}, {x[i + 1], y_mid, zb}, {x[i], y_mid, zb});
    for (double xs : {x0, x1})
      quad({xs, y_mid, za}, {xs, y_out, za}, {xs, y_out, zb}, {xs, y_mid, zb});
  }
  return triangles;
}

std::string ascii_stl(const std::vector<Triangle> &triangles, const std::string &name)
{
  std::string out = "solid " + name + "\n";
  char line[160];
  for (const Triangle &t : triangles) {
    Vertex normal = cross(minus(t[1], t[0]), minus(t[2], t[0]));
    const double length = norm(normal);
    if (length > 0.0)
      for (double &c : normal) c /= length;
    snprintf(line, sizeof(line), "  facet normal %.17g %.17g %.17g\n    outer loop\n", normal[0],
             normal[1], normal[2]);
    out += line;
    for (const Vertex &v : t) {
      snprintf(line, sizeof(line), "      vertex %.17g %.17g %.17g\n", v[0], v[1], v[2]);
      out += line;
    }
    out += "    endloop\n  endfacet\n";
  }
  return out + "endsolid " + name + "\n";
}

double smallest_angle_degrees(const std::vector<Triangle> &triangles)
{
  double smallest = 180.0;
  for (const Triangle &t : triangles)
    for (int i = 0; i < 3; ++i) {
      const Vertex a = minus(t[(i + 1) % 3], t[i]), b = minus(t[(i + 2) % 3], t[i]);
      const double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (norm(a) * norm(b));
      smallest = std::min(smallest, acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / M_PI);
    }
  return smallest;
}

}  // namespace tapcell
