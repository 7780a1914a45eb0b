/* tapcell: the physics and bookkeeping of `fix tap`, free of LIGGGHTS. */

#include "tap_logic.h"

#include <cmath>
#include <sstream>

#include "style_arguments.h"

namespace tapcell {

TapSettings parse_tap_arguments(const std::vector<std::string> &args)
{
  TapSettings settings;
  bool have_energy = false, have_taps = false;
  // A step keyword and its time keyword say the same thing: only one of each pair.
  std::vector<std::string> given;
  auto once = [&](const std::string &keyword, const std::string &other) {
    for (const std::string &g : given)
      if (g == other)
        throw TapArgumentError("'" + keyword + "' and '" + other +
                               "' set the same thing; give one of them");
    given.push_back(keyword);
  };
  size_t i = 0;
  // Every keyword takes one value except `compute`, which takes one ID per use
  // and may be repeated, and `restart`, which takes two.
  auto value_of = [&](const std::string &keyword) -> const std::string & {
    if (i + 1 >= args.size()) throw TapArgumentError("'" + keyword + "' needs a value");
    return args[++i];
  };
  for (; i < args.size(); ++i) {
    const std::string &keyword = args[i];
    if (keyword == "energy") {
      settings.energy = positive_number(keyword, value_of(keyword));
      have_energy = true;
    } else if (keyword == "taps") {
      settings.taps = positive_integer(keyword, value_of(keyword));
      have_taps = true;
    } else if (keyword == "threshold") {
      settings.threshold = positive_number(keyword, value_of(keyword));
    } else if (keyword == "hold") {
      once(keyword, "hold_time");
      settings.hold = positive_integer(keyword, value_of(keyword));
    } else if (keyword == "every") {
      once(keyword, "sample_time");
      settings.every = positive_integer(keyword, value_of(keyword));
    } else if (keyword == "max_steps") {
      once(keyword, "max_time");
      settings.max_steps = positive_integer(keyword, value_of(keyword));
    } else if (keyword == "hold_time") {
      once(keyword, "hold");
      settings.hold_time = positive_number(keyword, value_of(keyword));
    } else if (keyword == "sample_time") {
      once(keyword, "every");
      settings.sample_time = positive_number(keyword, value_of(keyword));
    } else if (keyword == "max_time") {
      once(keyword, "max_steps");
      settings.max_time = positive_number(keyword, value_of(keyword));
    } else if (keyword == "gravity") {
      settings.gravity = positive_number(keyword, value_of(keyword));
    } else if (keyword == "settle") {
      settings.settle_first = yes_no(keyword, value_of(keyword));
    } else if (keyword == "file") {
      settings.file = value_of(keyword);
    } else if (keyword == "compute") {
      settings.computes.push_back(value_of(keyword));
    } else if (keyword == "dump") {
      settings.dump_id = value_of(keyword);
    } else if (keyword == "restart") {
      settings.restart_every = parse_integer(keyword, value_of(keyword));
      if (settings.restart_every < 0)
        throw TapArgumentError("'restart' must be >= 0 (0: no restart files), got " +
                               std::to_string(settings.restart_every));
      settings.restart_file = value_of(keyword);
    } else {
      throw TapArgumentError("unknown keyword '" + keyword + "'");
    }
  }
  if (!have_energy) throw TapArgumentError("missing required keyword 'energy'");
  if (!have_taps) throw TapArgumentError("missing required keyword 'taps'");
  // Checked here when both are in the same unit; jam_steps() checks the mixed cases
  // once the timestep is known.
  if (settings.hold_time == 0.0 && settings.max_time == 0.0 &&
      settings.hold >= settings.max_steps)
    throw TapArgumentError("'hold' (" + std::to_string(settings.hold) +
                           ") must be smaller than 'max_steps' (" +
                           std::to_string(settings.max_steps) + ")");
  if (settings.hold_time > 0.0 && settings.max_time > 0.0 &&
      settings.hold_time >= settings.max_time)
    throw TapArgumentError("'hold_time' (" + std::to_string(settings.hold_time) +
                           " s) must be smaller than 'max_time' (" +
                           std::to_string(settings.max_time) + " s)");
  return settings;
}

long steps_in(double seconds, double dt)
{
  const double quotient = seconds / dt;
  const double nearest = std::round(quotient);
  const double steps =
      std::fabs(quotient - nearest) <= 1e-9 * std::fmax(1.0, quotient) ? nearest
                                                                      : std::ceil(quotient);
  return steps < 1.0 ? 1L : static_cast<long>(steps);
}

JamSteps jam_steps(const TapSettings &settings, double dt)
{
  if (!(dt > 0.0)) throw TapArgumentError("the timestep must be > 0");
  JamSteps steps;
  steps.hold = settings.hold_time > 0.0 ? steps_in(settings.hold_time, dt) : settings.hold;
  steps.every =
      settings.sample_time > 0.0 ? steps_in(settings.sample_time, dt) : settings.every;
  steps.max_steps =
      settings.max_time > 0.0 ? steps_in(settings.max_time, dt) : settings.max_steps;
  if (steps.hold >= steps.max_steps)
    throw TapArgumentError("the hold of " + std::to_string(steps.hold) +
                           " steps must be shorter than the " +
                           std::to_string(steps.max_steps) + " steps of 'max_steps'/'max_time'");
  return steps;
}

double lift_speed(double energy_mgd, double gravity, double diameter)
{
  return std::sqrt(2.0 * gravity * energy_mgd * diameter);
}

double flight_time(double speed, double gravity)
{
  return 2.0 * speed / gravity;
}

double energy_in_mgd(double energy_per_grain, double mass, double gravity, double diameter)
{
  return energy_per_grain / (mass * gravity * diameter);
}

ContactTimes contact_times(double diameter, double density, double youngs, double poisson,
                           double impact_speed)
{
  const double pi = 3.14159265358979323846;
  const double radius = 0.5 * diameter;
  const double mass = density * pi / 6.0 * diameter * diameter * diameter;
  const double shear = youngs / (2.0 * (1.0 + poisson));
  const double plane = youngs / (1.0 - poisson * poisson);  // E / (1 - nu^2)
  // Two bodies of this material, grain and grain or grain and the decks' walls (which
  // LIGGGHTS gives the grains' material, wall/gran ... type 1): E* = E / (2 (1 - nu^2)).
  auto hertz = [&](double m, double r, double e) {
    return 2.87 * std::pow(m * m / (r * e * e * impact_speed), 0.2);
  };
  ContactTimes times;
  times.rayleigh = pi * radius * std::sqrt(density / shear) / (0.1631 * poisson + 0.8766);
  times.hertz_pair = hertz(0.5 * mass, 0.5 * radius, 0.5 * plane);
  times.hertz_wall = hertz(mass, radius, 0.5 * plane);
  return times;
}

double checked_gravity(const double g[3], bool z_periodic, double keyword_gravity)
{
  const double magnitude = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (magnitude == 0.0)
    throw TapArgumentError("needs a downward 'fix gravity' (along -z): without it the grains "
                           "float and no state is jammed");
  if (std::fabs(g[0]) > 1e-9 * magnitude || std::fabs(g[1]) > 1e-9 * magnitude || g[2] > 0.0)
    throw TapArgumentError("needs gravity along -z (down onto the floor), but fix gravity "
                           "points along (" + std::to_string(g[0] / magnitude) + ", " +
                           std::to_string(g[1] / magnitude) + ", " +
                           std::to_string(g[2] / magnitude) + ")");
  if (z_periodic)
    throw TapArgumentError("needs a floor: the box is periodic in z, along gravity");
  if (keyword_gravity > 0.0 && std::fabs(keyword_gravity - magnitude) > 1e-6 * magnitude)
    throw TapArgumentError("'gravity' " + std::to_string(keyword_gravity) +
                           " m/s^2 disagrees with fix gravity, " + std::to_string(magnitude) +
                           " m/s^2");
  return magnitude;
}

bool disk_has_room(double available, double needed)
{
  if (available < 0.0) return true;   // the file system cannot be asked: do not block
  return available > 0.0 && available >= needed;
}

long long dump_cut_offset(std::istream &dump, long long step)
{
  std::string line;
  long long offset = 0;
  while (true) {
    const long long here = offset;
    if (!std::getline(dump, line)) return -1;
    offset += static_cast<long long>(line.size()) + 1;
    if (line.compare(0, 14, "ITEM: TIMESTEP") != 0) continue;
    std::string number;
    // Cut off after its header, or inside its step (no line end after it).
    if (!std::getline(dump, number) || dump.eof()) return here;
    offset += static_cast<long long>(number.size()) + 1;
    try {
      size_t used = 0;
      const long long frame_step = std::stoll(number, &used);
      if (used != number.size() || frame_step > step) return here;
    } catch (const std::exception &) {
      return here;                                    // a step that cannot be read
    }
  }
}

std::string table_rows_error(std::istream &table, long tap)
{
  std::string line;
  long expected = -1;           // the next row's tap; -1 before the first row
  long later = -1;              // the first row of a tap after `tap`, where there is one
  long number = 0;
  while (std::getline(table, line)) {
    ++number;
    std::istringstream words(line);
    std::string first;
    if (!(words >> first) || first.find_first_not_of("0123456789") != std::string::npos)
      continue;                 // a comment, the header, an empty line
    const long row = std::stol(first);
    const std::string where = "line " + std::to_string(number);
    if (row > tap) {
      if (later < 0) later = row;
      continue;
    }
    if (later >= 0)
      return where + ": a row of tap " + std::to_string(row) + " after one of tap " +
             std::to_string(later) + " (the rows are out of sequence)";
    if (expected < 0 && row > 1)
      return where + ": the first row is of tap " + std::to_string(row) +
             " (a table begins at tap 0 or 1): rows are missing";
    if (expected >= 0 && row != expected)
      return where + ": a row of tap " + std::to_string(row) + " where tap " +
             std::to_string(expected) + " comes next (" +
             (row < expected ? "a repeated tap" : "taps missing") + ")";
    expected = row + 1;
  }
  if (expected < 0) return "no row of tap " + std::to_string(tap) + " or before it";
  if (expected != tap + 1)
    return "the rows end at tap " + std::to_string(expected - 1) + ", the restart file is at tap " +
           std::to_string(tap) + ": rows are missing";
  return "";
}

TapCycle::TapCycle(long taps, double threshold, long hold, long max_steps, bool settle_first,
                   long every)
    : taps_(taps), threshold_(threshold), hold_(hold), max_steps_(max_steps),
      settle_first_(settle_first), every_(every < 1 ? 1 : every)
{
}

void TapCycle::set_jam_steps(const JamSteps &steps)
{
  hold_ = steps.hold;
  every_ = steps.every < 1 ? 1 : steps.every;
  max_steps_ = steps.max_steps;
}

bool TapCycle::needs_sample() const
{
  if (phase_ == TapPhase::Done) return false;
  const long next = steps_in_tap_ + 1;
  if (phase_ == TapPhase::Flight && next < flight_steps_) return false;
  return next % every_ == 0;
}

bool TapCycle::wants_lift_now() const
{
  if (phase_ != TapPhase::Settling || lifted_) return false;
  // Either this jammed state is recorded already (a run resumed from a restart
  // written after the last tap), or the run starts with a lift instead of a settle.
  return recorded_tap_ == taps_done_ || (!settle_first_ && recorded_tap_ < 0);
}

TapEvent TapCycle::advance(double ke_per_grain_mgd)
{
  if (phase_ == TapPhase::Done) return TapEvent::None;
  ++steps_in_tap_;
  if (phase_ == TapPhase::Flight) {
    // The jam test stays off until the grains are back at the release height.
    if (steps_in_tap_ < flight_steps_) return TapEvent::None;
    phase_ = TapPhase::Settling;
  }
  if (steps_in_tap_ % every_ == 0) {
    if (ke_per_grain_mgd >= threshold_) {
      quiet_since_ = -1;
    } else {
      if (quiet_since_ < 0) quiet_since_ = steps_in_tap_;
      if (steps_in_tap_ - quiet_since_ + 1 >= hold_) return record(TapEvent::Record);
    }
  }
  if (steps_in_tap_ >= max_steps_) return record(TapEvent::RecordTimedOut);
  return TapEvent::None;
}

TapEvent TapCycle::record(TapEvent event)
{
  if (lifted_) ++taps_done_;
  lifted_ = false;
  recorded_tap_ = taps_done_;
  if (taps_done_ >= taps_) phase_ = TapPhase::Done;
  return event;
}

void TapCycle::start_flight()
{
  phase_ = TapPhase::Flight;
  lifted_ = true;
  steps_in_tap_ = 0;
  quiet_since_ = -1;
}

void TapCycle::save(double *state) const
{
  state[0] = static_cast<double>(phase_);
  state[1] = static_cast<double>(taps_done_);
  state[2] = static_cast<double>(recorded_tap_);
  state[3] = static_cast<double>(steps_in_tap_);
  state[4] = static_cast<double>(quiet_since_);
  state[5] = lifted_ ? 1.0 : 0.0;
}

void TapCycle::load(const double *state)
{
  phase_ = static_cast<TapPhase>(static_cast<int>(state[0]));
  taps_done_ = static_cast<long>(state[1]);
  recorded_tap_ = static_cast<long>(state[2]);
  steps_in_tap_ = static_cast<long>(state[3]);
  quiet_since_ = static_cast<long>(state[4]);
  lifted_ = state[5] != 0.0;
  // A resumed run may ask for more or fewer taps than the one that wrote the restart.
  if (taps_done_ >= taps_) {
    phase_ = TapPhase::Done;
    lifted_ = false;
  } else if (phase_ == TapPhase::Done) {
    phase_ = TapPhase::Settling;
  }
}

}  // namespace tapcell
