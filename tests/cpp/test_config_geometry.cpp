// Unit tests of compute configgroups' geometry: bracelets, groups, the 2-D Voronoi
// cell, periodic images, the neighbour candidates and their order.

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "config_geometry.h"

using namespace tapcell;

namespace {

std::vector<Point2> triangular_shell(double a, double angle0)
{
  std::vector<Point2> points;
  for (int k = 0; k < 6; ++k) {
    const double phi = angle0 + k * M_PI / 3.0;
    points.push_back({a * std::cos(phi), a * std::sin(phi)});
  }
  return points;
}

// Points of a triangular lattice (spacing a) within radius r of the origin, origin excluded.
std::vector<Point2> triangular_lattice(double a, double r)
{
  std::vector<Point2> points;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) {
      const double x = a * (i + 0.5 * j), z = a * j * std::sqrt(3.0) / 2.0;
      if ((i || j) && std::hypot(x, z) < r) points.push_back({x, z});
    }
  return points;
}

}  // namespace

TEST(Bracelets, ThirteenConfigurationsWithThePaperMultiplicities)
{
  std::set<int> configurations;
  int per_group[6] = {0, 0, 0, 0, 0, 0};
  for (int code = 0; code < 64; ++code) {
    const int c = configuration_of_ring(code);
    ASSERT_GE(c, 1);
    ASSERT_LE(c, 13);
    configurations.insert(c);
    per_group[group_of_configuration(c)]++;
  }
  EXPECT_EQ(configurations.size(), 13u);
  EXPECT_EQ(per_group[0], 0);
  EXPECT_EQ(per_group[1], 9);   // a
  EXPECT_EQ(per_group[2], 14);  // b
  EXPECT_EQ(per_group[3], 18);  // c
  EXPECT_EQ(per_group[4], 15);  // d
  EXPECT_EQ(per_group[5], 8);   // e
  EXPECT_EQ(group_of_configuration(0), 0);
}

TEST(Bracelets, RotationAndMirrorInvariance)
{
  for (int code = 0; code < 64; ++code) {
    int rotated = ((code << 1) | (code >> 5)) & 63;
    int mirrored = 0;
    for (int k = 0; k < 6; ++k)
      if (code & (1 << k)) mirrored |= 1 << ((6 - k) % 6);
    EXPECT_EQ(canonical_ring(rotated), canonical_ring(code));
    EXPECT_EQ(canonical_ring(mirrored), canonical_ring(code));
  }
}

TEST(Classify, KnownRings)
{
  // Neighbours in angular order; side 0 = the centre's wall.
  EXPECT_EQ(classify(0, {0, 1, 1, 0, 1, 1}), 5);   // straight stripe SOOSOO
  EXPECT_EQ(classify(0, {0, 1, 0, 1, 1, 1}), 4);   // zigzag SOSOOO
  EXPECT_EQ(classify(1, {1, 1, 1, 1, 1, 1}), 13);  // all on one wall
  EXPECT_EQ(classify(1, {0, 0, 0, 0, 0, 0}), 1);
  EXPECT_EQ(classify(0, {1, 0, 1, 1, 0, 1}), classify(1, {0, 1, 0, 0, 1, 0}));  // exchange
  EXPECT_EQ(classify(0, {0, 1, 1, 0, 1}), 0);      // not 6 neighbours
}

TEST(Voronoi, PerfectTriangularLatticeHasAreaSqrt3Over2)
{
  const VoronoiCell cell = voronoi_cell(triangular_lattice(1.0, 2.5), 2.5, 1e-9);
  EXPECT_TRUE(cell.closed);
  EXPECT_NEAR(cell.area, std::sqrt(3.0) / 2.0, 1e-12);
  EXPECT_EQ(cell.neighbours.size(), 6u);
}

TEST(Voronoi, NeighboursComeInAngularOrder)
{
  const std::vector<Point2> shell = triangular_shell(1.0, 0.3);
  // Give them in a scrambled order.
  const std::vector<Point2> scrambled = {shell[3], shell[0], shell[5], shell[1], shell[4],
                                         shell[2]};
  const VoronoiCell cell = voronoi_cell(scrambled, 2.5, 1e-9);
  ASSERT_EQ(cell.neighbours.size(), 6u);
  double previous = -10.0;
  int wraps = 0;
  for (int index : cell.neighbours) {
    const double phi = std::atan2(scrambled[index].z, scrambled[index].x);
    if (phi < previous) ++wraps;
    previous = phi;
  }
  EXPECT_LE(wraps, 1);  // counter-clockwise, one wrap through -pi at most
}

TEST(Voronoi, SquareLatticeDropsZeroLengthDiagonalEdges)
{
  std::vector<Point2> square;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      if (i || j) square.push_back({double(i), double(j)});
  const VoronoiCell cell = voronoi_cell(square, 2.5, 1e-9);
  EXPECT_TRUE(cell.closed);
  EXPECT_NEAR(cell.area, 1.0, 1e-12);
  EXPECT_EQ(cell.neighbours.size(), 4u);
}

TEST(Voronoi, GrainOnTheFloorOrSurfaceIsOpen)
{
  // Only the upper half of the lattice: like a grain in the floor row.
  std::vector<Point2> upper;
  for (const Point2 &p : triangular_lattice(1.0, 2.5))
    if (p.z >= -1e-12) upper.push_back(p);
  EXPECT_FALSE(voronoi_cell(upper, 2.5, 1e-9).closed);
  EXPECT_FALSE(voronoi_cell({}, 2.5, 1e-9).closed);
}

TEST(Voronoi, DistortedCellAreaByShoelace)
{
  // A rectangle lattice 1 x 0.8: cell area 0.8.
  std::vector<Point2> rect;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      if (i || j) rect.push_back({1.0 * i, 0.8 * j});
  EXPECT_NEAR(voronoi_cell(rect, 2.5, 1e-9).area, 0.8, 1e-12);
}

TEST(Periodic, WrapIntoCell)
{
  EXPECT_NEAR(wrap_into_cell(0.3, 0.0, 1.0), 0.3, 1e-15);
  EXPECT_NEAR(wrap_into_cell(1.3, 0.0, 1.0), 0.3, 1e-15);
  EXPECT_NEAR(wrap_into_cell(-0.7, 0.0, 1.0), 0.3, 1e-15);
  EXPECT_NEAR(wrap_into_cell(69.5, 0.0, 69.0), 0.5, 1e-12);
  EXPECT_NEAR(wrap_into_cell(-0.5, -1.0, 69.0), -0.5, 1e-12);   // already inside
  EXPECT_NEAR(wrap_into_cell(-1.5, -1.0, 69.0), 67.5, 1e-12);   // -1.5 + 69
}

#include "config_settings.h"

namespace {

std::string settings_error(const std::vector<std::string> &args)
{
  try {
    parse_config_arguments(args);
  } catch (const ConfigArgumentError &e) {
    return e.what();
  }
  return "";
}

}  // namespace

namespace {

// A jittered triangular lattice of grains with shuffled atom IDs.
void jittered_lattice(std::vector<Point2> &positions, std::vector<int> &tags, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);
  for (int row = 0; row < 12; ++row)
    for (int col = 0; col < 15; ++col)
      positions.push_back({col + 0.5 * (row % 2) + jitter(rng), 0.87 * row + jitter(rng)});
  for (size_t k = 0; k < positions.size(); ++k) tags.push_back(1000 + 7 * static_cast<int>(k));
  std::shuffle(tags.begin(), tags.end(), rng);
}

}  // namespace

TEST(Candidates, ExactlyTheGrainsWithinReach)
{
  std::vector<Point2> positions;
  std::vector<int> tags;
  jittered_lattice(positions, tags, 10007);
  const double reach = 2.5;
  const CandidateFinder finder(positions, tags, reach);
  std::vector<Candidate> found;
  for (int c = 0; c < static_cast<int>(positions.size()); ++c) {
    finder.find(c, found);
    std::set<int> brute, binned;
    for (int j = 0; j < static_cast<int>(positions.size()); ++j) {
      const double dx = positions[j].x - positions[c].x, dz = positions[j].z - positions[c].z;
      if (j != c && dx * dx + dz * dz < reach * reach) brute.insert(j);
    }
    for (const Candidate &k : found) {
      binned.insert(k.index);
      EXPECT_EQ(k.tag, tags[k.index]);
      EXPECT_EQ(k.dx, positions[k.index].x - positions[c].x);
    }
    EXPECT_EQ(binned, brute) << "centre " << c;
  }
}

TEST(Candidates, SortedByAtomIdWhateverTheOrderOfTheGrains)
{
  std::vector<Point2> positions;
  std::vector<int> tags;
  jittered_lattice(positions, tags, 10009);
  // The same grains in another order (as another rank would hold them, ghosts mixed in).
  std::vector<int> order(positions.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::shuffle(order.begin(), order.end(), std::mt19937(10037));
  std::vector<Point2> positions2;
  std::vector<int> tags2;
  for (int k : order) {
    positions2.push_back(positions[k]);
    tags2.push_back(tags[k]);
  }
  const CandidateFinder first(positions, tags, 2.5), second(positions2, tags2, 2.5);
  std::vector<Candidate> a, b;
  for (size_t k = 0; k < order.size(); ++k) {
    first.find(order[k], a);
    second.find(static_cast<int>(k), b);
    ASSERT_EQ(a.size(), b.size());
    for (size_t m = 0; m < a.size(); ++m) {
      EXPECT_EQ(a[m].tag, b[m].tag);
      EXPECT_EQ(a[m].dx, b[m].dx);
      EXPECT_EQ(a[m].dz, b[m].dz);
      if (m > 0) EXPECT_LT(a[m - 1].tag, a[m].tag);
    }
    // and so the Voronoi cell is the same to the last bit
    std::vector<Point2> pa, pb;
    for (size_t m = 0; m < a.size(); ++m) {
      pa.push_back({a[m].dx, a[m].dz});
      pb.push_back({b[m].dx, b[m].dz});
    }
    EXPECT_EQ(voronoi_cell(pa, 2.5, 1e-6).area, voronoi_cell(pb, 2.5, 1e-6).area);
  }
}

TEST(ConfigSettings, KeywordsAndDefaults)
{
  ConfigSettings s = parse_config_arguments({});
  EXPECT_FALSE(s.have_walls);
  EXPECT_EQ(s.stripes, 9);
  EXPECT_DOUBLE_EQ(s.reach, 2.5);
  s = parse_config_arguments({"walls", "0", "0.0026", "rear", "0.0345", "0.1035", "0.0024",
                              "xrange", "0.1035", "0.0345", "stripes", "4", "touch", "0.05"});
  EXPECT_TRUE(s.have_walls);
  ASSERT_EQ(s.rear_steps.size(), 1u);
  EXPECT_TRUE(s.rear_steps[0].range.contains(0.05));
  EXPECT_FALSE(s.rear_steps[0].range.contains(0.11));
  ASSERT_EQ(s.xranges.size(), 1u);
  EXPECT_TRUE(s.xranges[0].contains(0.12));   // wraps through the periodic boundary
  EXPECT_TRUE(s.xranges[0].contains(0.01));
  EXPECT_FALSE(s.xranges[0].contains(0.05));
  EXPECT_EQ(s.stripes, 4);
  EXPECT_EQ(VectorLayout::size(9, 2), 14 + 54 + 22);
}

// The header line names every part of the vector where compute_vector writes it: the
// words read back give the same offsets as stripe() and range() for another stripe count.
TEST(VectorLayout, DescriptionNamesTheOffsetsItIsWrittenWith)
{
  std::istringstream words(VectorLayout::describe(5, 3));
  std::string kind, key;
  int value;
  std::map<std::string, int> layout;
  words >> kind;
  EXPECT_EQ(kind, "configgroups");
  while (words >> key >> value) layout[key] = value;
  EXPECT_EQ(layout.at("stripes"), 5);
  EXPECT_EQ(layout.at("ranges"), 3);
  EXPECT_EQ(layout.at("size"), VectorLayout::size(5, 3));
  EXPECT_EQ(layout.at("size"), 14 + 5 * 6 + 3 * 11);
  for (int s = 0; s < 5; ++s)
    EXPECT_EQ(layout.at("head") + s * layout.at("per_stripe"), VectorLayout::stripe(s));
  for (int r = 0; r < 3; ++r)
    EXPECT_EQ(layout.at("head") + 5 * layout.at("per_stripe") + r * layout.at("per_range"),
              VectorLayout::range(5, r));
  EXPECT_EQ(layout.at("rho_a"), VectorLayout::kRho + 1);
  EXPECT_EQ(layout.at("area_a"), VectorLayout::kArea + 1);
  EXPECT_EQ(layout.at("grains"), static_cast<int>(VectorLayout::kGrains));
  EXPECT_EQ(layout.size(), 12u);
}

TEST(ConfigSettings, ErrorsNameTheArgument)
{
  EXPECT_NE(settings_error({"walls", "1", "0"}).find("'walls'"), std::string::npos);
  EXPECT_NE(settings_error({"walls", "0"}).find("'walls'"), std::string::npos);
  EXPECT_NE(settings_error({"stripes", "2.5"}).find("'stripes'"), std::string::npos);
  EXPECT_NE(settings_error({"reach", "abc"}).find("'reach'"), std::string::npos);
  EXPECT_NE(settings_error({"touch", "0"}).find("'touch'"), std::string::npos);
  EXPECT_NE(settings_error({"rear", "1", "1", "0.002"}).find("'rear'"), std::string::npos);
  EXPECT_NE(settings_error({"bogus"}).find("'bogus'"), std::string::npos);
}

TEST(ConfigSettings, CheckedAgainstTheBox)
{
  // The coupled deck's box: 0.138 m long, y from -eps to W2 + eps; its walls and steps.
  const double L = 0.138, eps = 2e-5, W2 = 0.0026;
  auto check = [&](const std::string &text) -> std::string {
    std::vector<std::string> args;
    std::string word;
    for (char c : text + " ") {
      if (c == ' ') {
        if (!word.empty()) args.push_back(word);
        word.clear();
      } else {
        word += c;
      }
    }
    try {
      tapcell::check_against_box(tapcell::parse_config_arguments(args), 0.0, L, -eps, W2 + eps);
    } catch (const tapcell::ConfigArgumentError &e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(check("walls 0 0.0026 rear 0.0345 0.1035 0.0024 xrange 0.0345 0.1035 "
                  "xrange 0.1035 0.0345"), "");
  EXPECT_NE(check("walls -1 1").find("'walls' -1 1 lie outside the box's y range"),
            std::string::npos);
  EXPECT_NE(check("walls 0 0.0026 xrange 0.1 0.2").find("'xrange' 0.1 0.2 lies outside"),
            std::string::npos);
  EXPECT_NE(check("walls 0 0.0026 rear 0.0345 0.1035 0.003").find("'rear' wall at y = 0.003"),
            std::string::npos);
  EXPECT_NE(check("walls 0.001 0.0026 rear 0.0345 0.1035 0.0005").find("'rear' wall"),
            std::string::npos);
  EXPECT_NE(check("walls 0 0.0026 rear -0.01 0.1 0.0024").find("'rear' -0.01 0.1 lies outside"),
            std::string::npos);
}
