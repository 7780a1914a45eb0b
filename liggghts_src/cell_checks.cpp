/* tapcell: the checks of the decks' cell variables, free of LIGGGHTS. */

#include "cell_checks.h"

#include <cmath>
#include <sstream>

namespace tapcell {

namespace {

// Not part of cell.txt: they say how the run goes on, not which cell it is.
const char *const kRunVariables[] = {"taps", "dt", "out", "resume", "overwrite",
                                     "restart_from"};

bool is_run_variable(const std::string &name)
{
  for (const char *run : kRunVariables)
    if (name == run) return true;
  return false;
}

std::string bad(const std::string &name, const std::string &rule, const std::string &value)
{
  return "deck variable '" + name + "' must be " + rule + ", got " + value;
}

double number_of(const CellRequest &request, const std::string &name, const std::string &rule)
{
  const std::string text = request.value(name);
  try {
    return parse_number(name, text);
  } catch (const ArgumentError &) {
    throw ArgumentError(bad(name, rule, text.empty() ? "nothing" : text));
  }
}

long long whole_number(const CellRequest &request, const std::string &name,
                       const std::string &rule)
{
  const double value = number_of(request, name, rule);
  if (value != std::floor(value) || std::fabs(value) > 9e15)
    throw ArgumentError(bad(name, rule, request.value(name)));
  return static_cast<long long>(value);
}

void require(bool ok, const CellRequest &request, const std::string &name,
             const std::string &rule)
{
  if (!ok) throw ArgumentError(bad(name, rule, request.value(name)));
}

}  // namespace

std::string CellRequest::value(const std::string &name) const
{
  for (const auto &pair : values)
    if (pair.first == name) return pair.second;
  return "";
}

CellRequest parse_cell_request(const std::vector<std::string> &args)
{
  if (args.empty() || (args[0] != "pure" && args[0] != "coupled"))
    throw ArgumentError("the first argument must be 'pure' or 'coupled'");
  if (args.size() % 2 == 0) throw ArgumentError("every variable needs a value");
  CellRequest request;
  request.kind = args[0];
  for (size_t i = 1; i + 1 < args.size(); i += 2) request.values.push_back({args[i], args[i + 1]});
  return request;
}

bool is_prime(long long n)
{
  if (n < 2) return false;
  for (long long d = 2; d * d <= n; ++d)
    if (n % d == 0) return false;
  return true;
}

void check_cell_values(const CellRequest &request)
{
  const std::string width = "a number with 0 < delta < 0.45 (a monolayer)";
  if (request.kind == "pure") {
    const double delta = number_of(request, "delta", width);
    require(delta > 0.0 && delta < 0.45, request, "delta", width);
  } else {
    const double delta1 = number_of(request, "delta1", width);
    require(delta1 > 0.0 && delta1 < 0.45, request, "delta1", width);
    const double delta2 = number_of(request, "delta2", width);
    require(delta2 > 0.0 && delta2 < 0.45, request, "delta2", width);
    require(delta1 < delta2, request, "delta1",
            "smaller than delta2 = " + request.value("delta2") + " (the middle half is the narrow one)");
  }
  const std::string positive = "a number > 0";
  require(number_of(request, "dp", positive) > 0.0, request, "dp", positive);
  require(number_of(request, "energy", positive) > 0.0, request, "energy", positive);
  require(number_of(request, "gravity", positive) > 0.0, request, "gravity", positive);
  require(number_of(request, "dt", positive) > 0.0, request, "dt", positive);
  const long long length = whole_number(request, "length", "a whole number >= 4 (d_p)");
  require(length >= 4, request, "length", "a whole number >= 4 (d_p)");
  const std::string grains = "a whole number >= length (" + request.value("length") +
                             ": at least one row)";
  require(whole_number(request, "ngrains", grains) >= length, request, "ngrains", grains);
  const std::string prime = "a prime > 10000";
  const long long seed = whole_number(request, "seed", prime);
  require(seed > 10000 && is_prime(seed), request, "seed", prime);
  const std::string fill = request.value("fill");
  require(fill == "random" || fill == "stripes", request, "fill", "random or stripes");
  require(whole_number(request, "taps", "a whole number >= 1") >= 1, request, "taps",
          "a whole number >= 1");
  for (const char *flag : {"resume", "overwrite"}) {
    const long long value = whole_number(request, flag, "0 or 1");
    require(value == 0 || value == 1, request, flag, "0 or 1");
  }
}

std::string cell_line(const CellRequest &request)
{
  std::string line = "cell " + request.kind;
  for (const auto &pair : request.values)
    if (!is_run_variable(pair.first)) line += " " + pair.first + " " + pair.second;
  return line;
}

std::string cell_mismatch(const std::string &cell_file_text, const CellRequest &request)
{
  std::istringstream words(cell_file_text);
  std::string word, kind;
  words >> word >> kind;
  if (word != "cell") return "its cell.txt does not start with 'cell'";
  if (kind != request.kind) return "a " + kind + " cell in the run, " + request.kind + " asked";
  std::map<std::string, std::string> run;
  std::string name, value;
  while (words >> name >> value) run[name] = value;
  std::string differences;
  for (const auto &pair : request.values) {
    if (is_run_variable(pair.first)) continue;
    auto it = run.find(pair.first);
    const std::string held = it == run.end() ? "nothing" : it->second;
    // Numbers compare as numbers: 0.30 is 0.3.
    bool same = held == pair.second;
    if (!same) {
      try {
        same = parse_number(pair.first, held) == parse_number(pair.first, pair.second);
      } catch (const ArgumentError &) {
      }
    }
    if (!same)
      differences += (differences.empty() ? "" : ", ") + pair.first + " " + held +
                     " in the run, " + pair.second + " asked";
  }
  return differences;
}

}  // namespace tapcell
