/* tapcell: the physics and bookkeeping of `fix tap`, free of LIGGGHTS.

   Everything here is plain C++ so that it can be unit-tested without a LAMMPS
   instance; fix_tap.cpp is the thin LIGGGHTS glue around it.

   Units: energies per grain are in units of m g d_p (m: grain mass, g: gravity,
   d_p: grain diameter), the paper's unit for the agitation energy (Methods, "Discrete
   Element Method simulations": 3 to 100 m g d_p). */

#ifndef TAPCELL_TAP_LOGIC_H
#define TAPCELL_TAP_LOGIC_H

#include <istream>
#include <string>
#include <vector>

#include "style_arguments.h"

namespace tapcell {

// Thrown by parse_tap_arguments; the message names the offending argument.
typedef ArgumentError TapArgumentError;

struct TapSettings {
  double energy = 0.0;          // lift energy per grain, m g d_p (required)
  long taps = 0;                // number of taps S (required)
  double threshold = 1.0e-5;    // jammed: translational KE per grain below this, m g d_p
  long hold = 500;              // ... for this many consecutive steps
  long every = 10;              // sample the kinetic energy every this many steps
  long max_steps = 2000000;     // steps per tap after which the state is recorded anyway
  // The same three in seconds of simulated time (0 = not given; the step keyword
  // applies).  A time makes "jammed" independent of the timestep.
  double hold_time = 0.0;
  double sample_time = 0.0;
  double max_time = 0.0;
  double gravity = 0.0;         // m/s^2; 0 means "read it from fix gravity"
  bool settle_first = true;     // record the settled initial pile as tap 0 before tapping
  std::string file;             // per-tap table ("" = none)
  std::vector<std::string> computes;  // global computes whose values go into the table
  std::string dump_id;          // dump written at every jammed state ("" = none)
  long restart_every = 0;       // write a restart file every this many taps (0 = never)
  std::string restart_file;     // its name; '*' is replaced by the tap number
};

// Parses the arguments after "fix ID group tap".  Throws TapArgumentError.
TapSettings parse_tap_arguments(const std::vector<std::string> &args);

// The jam test in timesteps.
struct JamSteps {
  long hold;
  long every;
  long max_steps;
};

// Whole timesteps in a time: the nearest integer when the quotient is one up to
// rounding (3e-3 / 6e-6 is 500, not 501), else rounded up.  At least 1.
long steps_in(double seconds, double dt);

// The jam test of `settings` in steps of `dt` (s): the *_time keywords converted,
// the step keywords as given.  Throws TapArgumentError if hold >= max_steps.
JamSteps jam_steps(const TapSettings &settings, double dt);

// Lift speed for a rigid lift that gives each grain the potential energy
// energy * m g d_p at the apex: m g h = E m g d_p and v0 = sqrt(2 g h).
double lift_speed(double energy_mgd, double gravity, double diameter);

// Ballistic time from release to return to the release height, 2 v0 / g.
double flight_time(double lift_speed, double gravity);

// Kinetic energy per grain in units of m g d_p.
double energy_in_mgd(double energy_per_grain, double mass, double gravity, double diameter);

// The timescales that bound the timestep of a Hertz contact model (s): the Rayleigh
// time pi R sqrt(rho/G) / (0.1631 nu + 0.8766) with G = E / (2 (1 + nu)), and the
// Hertz contact time 2.87 (m*^2 / (R* E*^2 v))^(1/5) of an impact at speed v, for two
// grains (m* = m/2, R* = R/2, E* = E / (2 (1 - nu^2))) and for a grain on a flat wall of
// the same material, as LIGGGHTS mixes a wall's moduli with the grain's (m* = m, R* = R,
// E* = E / (2 (1 - nu^2))); the measured contacts of inputs/impact.in last 1.06-1.10
// times these (the damping).
struct ContactTimes {
  double rayleigh;
  double hertz_pair;
  double hertz_wall;
};
ContactTimes contact_times(double diameter, double density, double youngs, double poisson,
                           double impact_speed);

// Checks the deck's gravity (the sum of its fix gravity vectors, m/s^2) for tapping:
// present, along -z (down onto the floor; z must not be periodic), and equal to the
// 'gravity' keyword if one was given (0: none).  Returns |g|; throws TapArgumentError
// with a message that says what is wrong.
double checked_gravity(const double g[3], bool z_periodic, double keyword_gravity);

// Whether a write of `needed` bytes into a file system with `available` bytes free
// leaves room: a restart file needs at least the size of the previous one (or an
// estimate), and a file system with nothing left has cut a write short.  A negative
// `available` (the file system cannot be asked) never blocks.
bool disk_has_room(double available, double needed);

// Where a dump file should end for a run resumed at `step`: the byte offset of the first
// frame ("ITEM: TIMESTEP" and its step on the next line) whose step is larger, or of a
// last frame too short to read its step; -1 when every frame is kept.
long long dump_cut_offset(std::istream &dump, long long step);

// What is wrong with the tap table a run resumed after tap `tap` appends to, or "" when
// nothing is.  A row is a line whose first word is a whole number (its tap); the header
// and the comments are not rows.  The rows up to `tap` must run from 0 (the settled
// filling) or 1 (a run that starts with a lift) to `tap`, each once and in order, and no
// such row may follow a row of a later tap (those are the taps the resumed run makes
// again, and go).
std::string table_rows_error(std::istream &table, long tap);

enum class TapPhase { Settling = 0, Flight = 1, Done = 2 };

// What one timestep of the cycle asks the fix to do.
enum class TapEvent {
  None,       // keep integrating
  Record,     // the current state is a jammed state: record it, then ...
  RecordTimedOut,  // ... or the settling took max_steps: record it marked as not jammed
};

// The tap cycle: settle (wait for jam) -> record -> lift -> flight -> settle ...
// One call of advance() per timestep.  After a Record event the caller asks
// finished(); if false it lifts the grains and calls start_flight().
class TapCycle {
 public:
  TapCycle(long taps, double threshold, long hold, long max_steps, bool settle_first,
           long every = 1);

  // Sets the number of timesteps of the ballistic flight, during which the jam
  // test is off (at the apex every grain is at rest for an instant).
  void set_flight_steps(long steps) { flight_steps_ = steps; }
  // Sets the jam test in steps (the constructor's values until then).
  void set_jam_steps(const JamSteps &steps);

  // One timestep.  The energy is read only on sampling steps (needs_sample()); on
  // the others any value may be passed.
  TapEvent advance(double ke_per_grain_mgd);
  // True when the next advance() reads the kinetic energy: a settling step whose
  // number in the tap is a multiple of `every` (the jam test samples, the allreduce
  // behind it is skipped on the other steps and during the flight).
  bool needs_sample() const;
  void start_flight();
  // True when the state just recorded was the last one.
  bool finished() const { return phase_ == TapPhase::Done; }

  TapPhase phase() const { return phase_; }
  long taps_done() const { return taps_done_; }       // lifts whose jam was recorded
  long recorded_tap() const { return recorded_tap_; }  // tap number of the last record
  long steps_in_tap() const { return steps_in_tap_; }
  // True when the grains should be lifted before the next timestep: the current
  // jammed state is recorded already (a resumed run), or the run starts with a
  // lift (settle_first off).
  bool wants_lift_now() const;

  // Restart state: a fixed-size list of numbers.
  static const int kStateSize = 6;
  void save(double *state) const;
  void load(const double *state);

 private:
  long taps_;
  double threshold_;
  long hold_;
  long max_steps_;
  bool settle_first_;
  long every_;
  long flight_steps_ = 0;

  TapPhase phase_ = TapPhase::Settling;
  long taps_done_ = 0;
  long recorded_tap_ = -1;
  long steps_in_tap_ = 0;
  long quiet_since_ = -1;  // step (in the tap) of the first quiet sample of the run
  bool lifted_ = false;  // a lift happened since the last record

  TapEvent record(TapEvent event);
};

}  // namespace tapcell

#endif
