/* tapcell: the checks of the decks' cell variables, free of LIGGGHTS. */

#include "cell_checks.h"

#include <cmath>
#include <sstream>

#include "tap_logic.h"

namespace tapcell {

namespace {

// kRunVariables (not part of cell.txt), kPhysicsVariables (compared on a resume, free to
// differ on a branch) and kCellVariables (compared on every resume, a branch too), from
// analysis/tapcell/data/cell_variables.txt, the list tapcell reads too.
#include "cell_variables.inc"
// A contact switch a run's cell.txt need not name: without it the run had LIGGGHTS'
// default, and a resume that asks for the default asks for the same physics.
const std::pair<const char *, const char *> kPhysicsDefaults[] = {
    {"tangential_damping", "on"}};

template <size_t N>
bool is_one_of(const std::string &name, const char *const (&names)[N])
{
  for (const char *known : names)
    if (name == known) return true;
  return false;
}

bool is_run_variable(const std::string &name) { return is_one_of(name, kRunVariables); }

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

void check_timestep_margin(const CellRequest &request)
{
  for (const char *name : {"youngs", "poisson", "density"})
    if (request.value(name).empty()) return;
  const std::string positive = "a number > 0";
  const double dp = number_of(request, "dp", positive);
  const double gravity = number_of(request, "gravity", positive);
  const double lift_speed = std::sqrt(2.0 * gravity * number_of(request, "energy", positive) * dp);
  const ContactTimes times = contact_times(dp, number_of(request, "density", positive),
                                           number_of(request, "youngs", positive),
                                           number_of(request, "poisson", positive), lift_speed);
  const double hertz = std::fmin(times.hertz_pair, times.hertz_wall);
  const double dt = number_of(request, "dt", positive);
  if (dt > kMaxDtOverRayleigh * times.rayleigh || dt > kMaxDtOverHertz * hertz) {
    std::ostringstream rule;
    rule << "at most " << kMaxDtOverRayleigh * 100 << " % of the Rayleigh time "
         << times.rayleigh << " s and " << kMaxDtOverHertz * 100
         << " % of the Hertz contact time " << hertz
         << " s of an impact at the lift speed (the integrator's margin)";
    throw ArgumentError(bad("dt", rule.str(), request.value("dt")));
  }
}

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
  for (size_t i = 1; i + 1 < args.size(); i += 2) {
    const std::string &name = args[i];
    if (!is_one_of(name, kRunVariables) && !is_one_of(name, kPhysicsVariables) &&
        !is_one_of(name, kCellVariables))
      throw ArgumentError("unknown variable '" + name +
                          "' (a deck variable's value with a space adds words to the line)");
    if (!request.value(name).empty())
      throw ArgumentError("deck variable '" + name + "' is given twice: a value with a space "
                          "(-var out \"DIR " + name + " 1\") adds words to check_cell's line");
    request.values.push_back({name, args[i + 1]});
  }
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
  std::ostringstream limit;
  limit << kDeltaMax;
  const std::string width = "a number with 0 < delta < " + limit.str() + " (a monolayer)";
  if (request.kind == "pure") {
    const double delta = number_of(request, "delta", width);
    require(delta > 0.0 && delta < kDeltaMax, request, "delta", width);
  } else {
    const double delta1 = number_of(request, "delta1", width);
    require(delta1 > 0.0 && delta1 < kDeltaMax, request, "delta1", width);
    const double delta2 = number_of(request, "delta2", width);
    require(delta2 > 0.0 && delta2 < kDeltaMax, request, "delta2", width);
    require(delta1 < delta2, request, "delta1",
            "smaller than delta2 = " + request.value("delta2") + " (the middle half is the narrow one)");
  }
  const std::string positive = "a number > 0";
  const std::string grain = "a diameter in m with 1e-5 <= dp <= 0.1";
  const double dp = number_of(request, "dp", grain);
  require(dp >= 1e-5 && dp <= 0.1, request, "dp", grain);
  require(number_of(request, "energy", positive) > 0.0, request, "energy", positive);
  require(number_of(request, "gravity", positive) > 0.0, request, "gravity", positive);
  require(number_of(request, "dt", positive) > 0.0, request, "dt", positive);
  // The contact and jam-test settings, where the deck hands them over (both decks do).
  for (const char *name : {"youngs", "density", "hold_time", "sample_time", "max_time"})
    if (!request.value(name).empty())
      require(number_of(request, name, positive) > 0.0, request, name, positive);
  if (!request.value("threshold").empty()) {
    // kinetic energy per grain, m g d_p: at or above the lift's 'energy' nothing is jammed
    const std::string rule = "a number with 0 < threshold < 0.01 energy (m g d_p)";
    const double threshold = number_of(request, "threshold", rule);
    require(threshold > 0.0 && threshold < 0.01 * number_of(request, "energy", positive),
            request, "threshold", rule);
  }
  if (!request.value("poisson").empty()) {
    const std::string rule = "a number with 0 <= poisson < 0.5";
    const double poisson = number_of(request, "poisson", rule);
    require(poisson >= 0.0 && poisson < 0.5, request, "poisson", rule);
  }
  if (!request.value("restitution").empty()) {
    const std::string rule = "a number with 0 < restitution <= 1";
    const double e = number_of(request, "restitution", rule);
    require(e > 0.0 && e <= 1.0, request, "restitution", rule);
  }
  if (!request.value("friction").empty()) {
    const std::string rule = "a number >= 0";
    require(number_of(request, "friction", rule) >= 0.0, request, "friction", rule);
  }
  if (!request.value("tangential_damping").empty()) {
    const std::string value = request.value("tangential_damping");
    require(value == "on" || value == "off", request, "tangential_damping", "on or off");
  }
  check_timestep_margin(request);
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

std::string cell_mismatch(const std::string &cell_file_text, const CellRequest &request,
                          bool branch)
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
    if (branch && is_one_of(pair.first, kPhysicsVariables)) continue;
    auto it = run.find(pair.first);
    std::string held = it == run.end() ? "nothing" : it->second;
    for (const auto &known : kPhysicsDefaults)
      if (it == run.end() && pair.first == known.first) held = known.second;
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
