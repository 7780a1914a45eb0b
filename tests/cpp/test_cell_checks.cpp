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
}

TEST(CellChecks, PrimesAndTheCellLine)
{
  EXPECT_TRUE(tapcell::is_prime(15485863));
  EXPECT_TRUE(tapcell::is_prime(32452843));
  EXPECT_FALSE(tapcell::is_prime(15485865));
  EXPECT_FALSE(tapcell::is_prime(1));
  const CellRequest request = tapcell::parse_cell_request(words(kPure));
  EXPECT_EQ(tapcell::cell_line(request),
            "cell pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
            "seed 15485863 fill random");
}

TEST(CellChecks, AResumedRunMustAskForItsOwnCell)
{
  const std::string held =
      "cell pure delta 0.3 dp 0.002 length 69 ngrains 6000 energy 3 gravity 9.81 "
      "seed 15485863 fill random\n";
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
