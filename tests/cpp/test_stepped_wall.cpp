// Unit tests of the coupled cell's stepped rear wall mesh (stepped_wall.h): it spans
// the narrow face and both steps with their exact area, has no tiny angle, is
// conforming along the steps, round-trips through its STL text, and refuses bad
// geometry naming the value.

#include <math.h>

#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "stepped_wall.h"

using tapcell::SteppedWall;
using tapcell::Triangle;
using tapcell::Vertex;

namespace {

SteppedWall cell(double delta_mid = 0.2, double delta_out = 0.3)
{
  SteppedWall wall;
  wall.length = 0.138;
  wall.height = 0.2;
  wall.dp = 0.002;
  wall.delta_mid = delta_mid;
  wall.delta_out = delta_out;
  return wall;
}

double area(const Triangle &t)
{
  const double a[3] = {t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]};
  const double b[3] = {t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]};
  const double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                       a[0] * b[1] - a[1] * b[0]};
  return 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
}

}  // namespace

TEST(SteppedWall, SpansTheNarrowFaceAndBothStepsWithTheirArea)
{
  const std::vector<Triangle> triangles = tapcell::stepped_wall_triangles(cell());
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9}, total = 0.0;
  for (const Triangle &t : triangles) {
    total += area(t);
    for (const Vertex &v : t)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], v[k]);
        hi[k] = std::max(hi[k], v[k]);
      }
  }
  EXPECT_DOUBLE_EQ(lo[0], 0.25 * 0.138);
  EXPECT_DOUBLE_EQ(hi[0], 0.75 * 0.138);
  EXPECT_DOUBLE_EQ(lo[1], 1.2 * 0.002);
  EXPECT_DOUBLE_EQ(hi[1], 1.3 * 0.002);
  EXPECT_EQ(lo[2], 0.0);
  EXPECT_EQ(hi[2], 0.2);
  // The narrow face (L/2 by H) and two steps (0.1 d_p by H).
  EXPECT_NEAR(total, 0.5 * 0.138 * 0.2 + 2 * 0.1 * 0.002 * 0.2, 1e-12);
}

TEST(SteppedWall, NoTinyAngles)
{
  for (double delta_out : {0.21, 0.3, 0.44})
    EXPECT_GT(tapcell::smallest_angle_degrees(tapcell::stepped_wall_triangles(cell(0.2, delta_out))),
              5.0)
        << delta_out;
}

TEST(SteppedWall, ConformingAlongTheSteps)
{
  // Every edge inside the mesh is shared by exactly two triangles, and the only edges
  // of one triangle are on the mesh's outline (z = 0, z = H, y = W_out, and the narrow
  // face's free sides do not exist: it ends on the steps).
  std::map<std::vector<double>, int> edges;
  for (const Triangle &t : tapcell::stepped_wall_triangles(cell()))
    for (int i = 0; i < 3; ++i) {
      Vertex a = t[i], b = t[(i + 1) % 3];
      if (b < a) std::swap(a, b);
      edges[{a[0], a[1], a[2], b[0], b[1], b[2]}] += 1;
    }
  for (const auto &edge : edges) {
    const std::vector<double> &e = edge.first;
    const bool outline = (e[2] == 0.0 && e[5] == 0.0) || (e[2] == 0.2 && e[5] == 0.2) ||
                         (e[1] == e[4] && fabs(e[1] - 1.3 * 0.002) < 1e-15);
    EXPECT_EQ(edge.second, outline ? 1 : 2);
  }
}

TEST(SteppedWall, StlRoundTripsAtFullPrecision)
{
  const std::vector<Triangle> triangles = tapcell::stepped_wall_triangles(cell());
  std::istringstream text(tapcell::ascii_stl(triangles, "w"));
  std::string line, word;
  std::vector<double> read;
  int facets = 0;
  while (std::getline(text, line)) {
    std::istringstream words(line);
    words >> word;
    if (word == "facet") ++facets;
    if (word != "vertex") continue;
    double c;
    while (words >> c) read.push_back(c);
  }
  ASSERT_EQ(facets, static_cast<int>(triangles.size()));
  ASSERT_EQ(read.size(), 9 * triangles.size());
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(read[9 * t + 3 * v + k], triangles[t][v][k]);
}

TEST(SteppedWall, BadGeometryIsNamed)
{
  const struct {
    SteppedWall wall;
    const char *needle;
  } cases[] = {{cell(0.3, 0.2), "delta1 (0.3) must be smaller than delta2 (0.2)"},
               {cell(0.3, 0.3), "must be smaller"},
               {cell(0.0, 0.2), "delta1 must satisfy 0 < delta1 < 0.45, got 0"},
               {cell(0.2, 0.5), "delta2 must satisfy"}};
  for (const auto &c : cases) {
    try {
      tapcell::stepped_wall_triangles(c.wall);
      ADD_FAILURE() << c.needle;
    } catch (const tapcell::ArgumentError &e) {
      EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << e.what();
    }
  }
  SteppedWall wall = cell();
  wall.height = -1.0;
  EXPECT_THROW(tapcell::check_stepped_wall(wall), tapcell::ArgumentError);
}
