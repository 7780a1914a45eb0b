// Unit tests of the decks' cell checks (check_cell): ranges named by variable, the
// cell.txt line, and a resumed run's cell against its folder's.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cell_checks.h"

using tapcell::ArgumentError;
using tapcell::CellRequest;

namespace {

std::vector<std::string> words(const std::string &text)
{
  std::vector<std::string> out;
  std::string word;
  for (char c : text + " ") {
    if (c == ' ') {
      if (!word.empty()) out.push_back(word);
      word.clear();
    } else {
      word += c;
    }
  }
  return out;
}

const std::string kPure =
    "pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 seed 15485863 "
    "fill random taps 10 dt 6e-6 out out/pure resume 0 overwrite 0";

// The message for the pure deck's defaults with one variable changed ("" if none).
std::string message_with(const std::string &name, const std::string &value,
                         const std::string &base = kPure)
{
  CellRequest request = tapcell::parse_cell_request(words(base));
  for (auto &pair : request.values)
    if (pair.first == name) pair.second = value;
  try {
    tapcell::check_cell_values(request);
  } catch (const ArgumentError &e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CellChecks, TheDecksDefaultsPass)
{
  EXPECT_EQ(message_with("delta", "0.3"), "");
  const std::string coupled =
      "coupled delta1 0.2 delta2 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random taps 10 dt 6e-6 out o resume 1 overwrite 0";
  EXPECT_EQ(message_with("delta1", "0.2", coupled), "");
}

TEST(CellChecks, EachBadValueIsNamedWithItsRange)
{
  EXPECT_EQ(message_with("delta", "-0.1"),
            "deck variable 'delta' must be a number with 0 < delta < 0.45 (a monolayer), "
            "got -0.1");
  EXPECT_NE(message_with("delta", "0").find("'delta'"), std::string::npos);
  EXPECT_NE(message_with("delta", "0.6").find("'delta'"), std::string::npos);
  // the width limit itself is out, just below it in
  EXPECT_NE(message_with("delta", "0.45").find("'delta'"), std::string::npos);
  EXPECT_EQ(message_with("delta", "0.4499"), "");
  EXPECT_EQ(message_with("seed", "4"), "deck variable 'seed' must be a prime > 10000, got 4");
  EXPECT_NE(message_with("seed", "-7").find("'seed'"), std::string::npos);
  EXPECT_NE(message_with("seed", "15485864").find("'seed'"), std::string::npos);  // even
  EXPECT_NE(message_with("ngrains", "5").find("'ngrains' must be a whole number >= length"),
            std::string::npos);
  EXPECT_NE(message_with("ngrains", "0").find("'ngrains'"), std::string::npos);
  EXPECT_EQ(message_with("fill", "nonsense"),
            "deck variable 'fill' must be random or stripes, got nonsense");
  EXPECT_NE(message_with("energy", "x").find("'energy' must be a number > 0, got x"),
            std::string::npos);
  EXPECT_NE(message_with("dt", "0").find("'dt'"), std::string::npos);
  EXPECT_NE(message_with("taps", "2.5").find("'taps'"), std::string::npos);
  EXPECT_NE(message_with("resume", "2").find("'resume' must be 0 or 1"), std::string::npos);
  const std::string coupled =
      "coupled delta1 0.3 delta2 0.2 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random taps 10 dt 6e-6 out o resume 0 overwrite 0";
  EXPECT_NE(message_with("delta1", "0.3", coupled).find("'delta1' must be smaller than delta2"),
            std::string::npos);
  EXPECT_NE(message_with("delta2", "0.3", coupled).find("'delta1'"), std::string::npos);
  // each width of the coupled cell alone has the pure cell's range (delta1 < delta2 kept)
  const std::string ordered =
      "coupled delta1 0.2 delta2 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random taps 10 dt 6e-6 out o resume 0 overwrite 0";
  EXPECT_NE(message_with("delta1", "0", ordered).find("'delta1' must be a number with 0 < "
                                                      "delta < 0.45"), std::string::npos);
  EXPECT_NE(message_with("delta2", "0.45", ordered).find("'delta2' must be a number with 0 < "
                                                         "delta < 0.45"), std::string::npos);
  // README and docs/reliability.md: gravity > 0, length a whole number >= 4, overwrite 0|1
  EXPECT_NE(message_with("gravity", "0").find("'gravity' must be a number > 0, got 0"),
            std::string::npos);
  EXPECT_NE(message_with("gravity", "-9.81").find("'gravity'"), std::string::npos);
  EXPECT_NE(message_with("length", "3").find("'length' must be a whole number >= 4 (d_p)"),
            std::string::npos);
  EXPECT_NE(message_with("length", "69.5").find("'length'"), std::string::npos);
  EXPECT_EQ(message_with("length", "4"), "");
  EXPECT_NE(message_with("overwrite", "2").find("'overwrite' must be 0 or 1"),
            std::string::npos);
  EXPECT_EQ(message_with("overwrite", "1"), "");
}

TEST(CellChecks, PrimesAndTheCellLine)
{
  EXPECT_TRUE(tapcell::is_prime(15485863));
  EXPECT_TRUE(tapcell::is_prime(32452843));
  EXPECT_FALSE(tapcell::is_prime(15485865));
  EXPECT_FALSE(tapcell::is_prime(1));
  // squares of primes: the trial division reaches the root itself
  EXPECT_FALSE(tapcell::is_prime(4));
  EXPECT_FALSE(tapcell::is_prime(10201));      // 101^2
  EXPECT_TRUE(tapcell::is_prime(10007));
  const CellRequest request = tapcell::parse_cell_request(words(kPure));
  // dt is physics: recorded, so that a resume at another dt is refused.
  EXPECT_EQ(tapcell::cell_line(request),
            "cell pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
            "seed 15485863 fill random dt 6e-6");
}

TEST(CellChecks, AValueWithASpaceCannotAddAKeywordPair)
{
  // -var out "DIR overwrite 1" puts these words on check_cell's line.
  try {
    tapcell::parse_cell_request(words(
        "pure delta 0.3 out DIR overwrite 1 resume 0 overwrite 0"));
    FAIL() << "a variable given twice was accepted";
  } catch (const ArgumentError &e) {
    EXPECT_NE(std::string(e.what()).find("'overwrite' is given twice"), std::string::npos)
        << e.what();
  }
  try {
    tapcell::parse_cell_request(words("pure delta 0.3 out DIR verbose 1"));
    FAIL() << "an unknown variable was accepted";
  } catch (const ArgumentError &e) {
    EXPECT_NE(std::string(e.what()).find("unknown variable 'verbose'"), std::string::npos)
        << e.what();
  }
}

TEST(CellChecks, ThePhysicsVariablesHaveRanges)
{
  const std::string base = kPure + " youngs 5e6 poisson 0.45 restitution 0.5 friction 0.1 "
                                   "tangential_damping on density 2500 threshold 1e-5 "
                                   "hold_time 3e-3 sample_time 6e-5 max_time 2.4";
  EXPECT_EQ(message_with("friction", "0", base), "");
  EXPECT_EQ(message_with("restitution", "1", base), "");
  EXPECT_NE(message_with("friction", "-0.1", base).find("'friction' must be a number >= 0"),
            std::string::npos);
  EXPECT_NE(message_with("restitution", "0", base).find("'restitution' must be"),
            std::string::npos);
  EXPECT_NE(message_with("restitution", "1.2", base).find("'restitution' must be"),
            std::string::npos);
  EXPECT_NE(message_with("poisson", "0.5", base).find("'poisson' must be"), std::string::npos);
  EXPECT_EQ(message_with("tangential_damping", "off", base), "");
  EXPECT_EQ(message_with("tangential_damping", "on", base), "");
  EXPECT_NE(message_with("tangential_damping", "0", base)
                .find("'tangential_damping' must be on or off, got 0"),
            std::string::npos);
  for (const char *name : {"youngs", "density", "hold_time", "sample_time", "max_time"})
    EXPECT_NE(message_with(name, "0", base).find(std::string("'") + name + "' must be a number > 0"),
              std::string::npos) << name;
}

TEST(CellChecks, AResumeComparesThePhysicsABranchDoesNot)
{
  const std::string held =
      "cell pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random dt 2e-5 friction 0.1\n";
  CellRequest request = tapcell::parse_cell_request(words(
      "pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 seed 15485863 "
      "fill random taps 10 dt 6e-6 friction 0 youngs 5e6 out o resume 1 overwrite 0"));
  EXPECT_EQ(tapcell::cell_mismatch(held, request),
            "dt 2e-5 in the run, 6e-6 asked, friction 0.1 in the run, 0 asked, "
            "youngs nothing in the run, 5e6 asked");
  EXPECT_EQ(tapcell::cell_mismatch(held, request, true), "");
  for (auto &pair : request.values)
    if (pair.first == "seed") pair.second = "32452843";
  EXPECT_EQ(tapcell::cell_mismatch(held, request, true),
            "seed 15485863 in the run, 32452843 asked");
}

TEST(CellChecks, ARunThatDoesNotNameTangentialDampingHadItOn)
{
  const std::string held =
      "cell pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random dt 2e-5\n";
  const std::string asked = "pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 "
                            "gravity 9.81 seed 15485863 fill random taps 10 dt 2e-5 out o "
                            "resume 1 overwrite 0 tangential_damping ";
  EXPECT_EQ(tapcell::cell_mismatch(held, tapcell::parse_cell_request(words(asked + "on"))), "");
  EXPECT_EQ(tapcell::cell_mismatch(held, tapcell::parse_cell_request(words(asked + "off"))),
            "tangential_damping on in the run, off asked");
  EXPECT_EQ(tapcell::cell_mismatch(held, tapcell::parse_cell_request(words(asked + "off")),
                                   true),
            "");
  const std::string off = held.substr(0, held.size() - 1) + " tangential_damping off\n";
  EXPECT_EQ(tapcell::cell_mismatch(off, tapcell::parse_cell_request(words(asked + "on"))),
            "tangential_damping off in the run, on asked");
}

TEST(CellChecks, AResumedRunMustAskForItsOwnCell)
{
  const std::string held =
      "cell pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random dt 6e-6\n";
  CellRequest request = tapcell::parse_cell_request(words(kPure));
  EXPECT_EQ(tapcell::cell_mismatch(held, request), "");
  // Run variables may change on a resume: more taps, another folder name.
  for (auto &pair : request.values)
    if (pair.first == "taps") pair.second = "300";
  EXPECT_EQ(tapcell::cell_mismatch(held, request), "");
  for (auto &pair : request.values) {
    if (pair.first == "delta") pair.second = "0.2";
    if (pair.first == "ngrains") pair.second = "690";
  }
  EXPECT_EQ(tapcell::cell_mismatch(held, request),
            "delta 0.3 in the run, 0.2 asked, ngrains 6000 in the run, 690 asked");
  // Numbers compare as numbers.
  for (auto &pair : request.values) {
    if (pair.first == "delta") pair.second = "0.30";
    if (pair.first == "ngrains") pair.second = "6000";
  }
  EXPECT_EQ(tapcell::cell_mismatch(held, request), "");
  const CellRequest coupled = tapcell::parse_cell_request(words(
      "coupled delta1 0.2 delta2 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random"));
  EXPECT_EQ(tapcell::cell_mismatch(held, coupled), "a pure cell in the run, coupled asked");
}

TEST(CellChecks, TheRequestItself)
{
  EXPECT_THROW(tapcell::parse_cell_request(words("round delta 0.3")), ArgumentError);
  EXPECT_THROW(tapcell::parse_cell_request(words("pure delta")), ArgumentError);
  EXPECT_NE(message_with("delta", "").find("got nothing"), std::string::npos);
}

TEST(CellChecks, ValuesLiggghtsWouldMisreadAreRefused)
{
  const std::string base = kPure + " youngs 5e6 poisson 0.45 restitution 0.5 friction 0.1 "
                                   "density 2500 threshold 1e-5 hold_time 3e-3 "
                                   "sample_time 6e-5 max_time 2.4";
  EXPECT_EQ(message_with("dt", "2e-5", base), "");
  // a hex float: strtod reads it, LIGGGHTS's variables do not
  EXPECT_NE(message_with("dp", "0x1p-9", base).find("'dp' must be a diameter in m"),
            std::string::npos);
  EXPECT_NE(message_with("energy", "nan", base).find("'energy' must be a number > 0"),
            std::string::npos);
  EXPECT_NE(message_with("dp", "2", base).find("1e-5 <= dp <= 0.1"), std::string::npos);
  EXPECT_NE(message_with("dp", "1e-7", base).find("1e-5 <= dp <= 0.1"), std::string::npos);
  EXPECT_NE(message_with("threshold", "0.5", base).find("0 < threshold < 0.01 energy"),
            std::string::npos);
  EXPECT_EQ(message_with("threshold", "0.029", base), "");
  // Rayleigh time of 2 mm glass at E = 5e6 Pa: 1.26e-4 s; 40 % of it is 5.0e-5 s
  EXPECT_EQ(message_with("dt", "4.5e-5", base), "");
  const std::string refused = message_with("dt", "1e-4", base);
  EXPECT_NE(refused.find("'dt' must be at most 40 % of the Rayleigh time"), std::string::npos)
      << refused;
}
