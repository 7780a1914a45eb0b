/* tapcell: fix tap, lift-and-release tapping of a granular packing.
   The tap cycle and the physics are in tap_logic.cpp; this file is the glue. */

#include "fix_tap.h"

#include <limits.h>
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>   // truncate

#include <fstream>
#include <sstream>
#include <vector>

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "dump.h"
#include "error.h"
#include "fix_gravity.h"
#include "fix_property_global.h"
#include "group.h"
#include "modify.h"
#include "output.h"
#include "signal_handling.h"
#include "update.h"
#include "write_restart.h"
#include "described_vector.h"
#include "private_access.h"
#include "restart_record.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

enum VectorEntry {
  TAPS_DONE, PHASE, STEPS_IN_TAP, KE_TRANS, KE_ROT, HEIGHT, TOP, LAST_RECORDED,
  DT_OVER_RAYLEIGH, DT_OVER_HERTZ, VECTOR_SIZE
};

tapcell::TapSettings parse_settings(Error *error, int narg, char **arg)
{
  std::vector<std::string> args(arg + 3, arg + narg);
  try {
    return tapcell::parse_tap_arguments(args);
  } catch (const tapcell::TapArgumentError &e) {
    std::string message = std::string("Illegal fix tap command: ") + e.what();
    error->all(FLERR, message.c_str());
  }
  return tapcell::TapSettings();  // not reached: error->all exits
}

}  // namespace

/* ---------------------------------------------------------------------- */

FixTap::FixTap(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg),
      settings_(parse_settings(error, narg, arg)),
      cycle_(settings_.taps, settings_.threshold, settings_.hold, settings_.max_steps,
             settings_.settle_first, settings_.every),
      jam_(tapcell::JamSteps{settings_.hold, settings_.every, settings_.max_steps}),
      gravity_(0.0), grain_mass_(0.0), grain_diameter_(0.0), floor_(0.0), ngrains_(0),
      sim_time_(0.0), ke_trans_(0.0), ke_rot_(0.0), dt_over_rayleigh_(0.0), dt_over_hertz_(0.0),
      dump_index_(-1), table_(NULL), table_ready_(false),
      requested_quit_(false), wall_at_last_record_(0.0), wall_at_start_(0.0),
      wall_at_start_of_taps_(0.0), wall_in_fix_(0.0), steps_this_run_(0), taps_at_start_(0)
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag)
    error->all(FLERR, "Fix tap requires atom_style granular (radius, rmass, omega)");

  gravity_dir_[0] = gravity_dir_[1] = 0.0;
  gravity_dir_[2] = -1.0;

  vector_flag = 1;
  size_vector = VECTOR_SIZE;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  nevery = 1;
  time_depend = 1;
}

FixTap::~FixTap()
{
  if (table_) fclose(table_);
}

int FixTap::setmask()
{
  return END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixTap::init()
{
  ngrains_ = group->count(igroup);
  if (ngrains_ == 0) {
    std::string message = std::string("Fix tap group '") + group->names[igroup] +
                          "' has no grains";
    error->all(FLERR, message.c_str());
  }

  if (modify->n_fixes_style("gravity") == 0)
    error->all(FLERR, "Fix tap needs a 'fix gravity' (downward, along -z) in the deck");
  // One tap cycle per run: two would lift the grains twice and share the table.
  for (int i = 0; i < modify->nfix; ++i)
    if (modify->fix[i] != this && strcmp(modify->fix[i]->style, "tap") == 0) {
      std::string message = std::string("Only one fix tap per run: '") + id + "' and '" +
                            modify->fix[i]->id + "'";
      error->all(FLERR, message.c_str());
    }

  computes_.clear();
  for (size_t k = 0; k < settings_.computes.size(); ++k) {
    const std::string &id = settings_.computes[k];
    int icompute = modify->find_compute(id.c_str());
    if (icompute < 0) {
      std::string message = "Fix tap 'compute': no compute with ID '" + id + "'";
      error->all(FLERR, message.c_str());
    }
    Compute *compute = modify->compute[icompute];
    if (!compute->scalar_flag && !compute->vector_flag) {
      std::string message = "Fix tap 'compute': compute '" + id +
                            "' has neither a global scalar nor a global vector";
      error->all(FLERR, message.c_str());
    }
    computes_.push_back(compute);
  }

  dump_index_ = -1;
  if (!settings_.dump_id.empty()) {
    for (int i = 0; i < output->ndump; ++i)
      if (settings_.dump_id == output->dump[i]->id) dump_index_ = i;
    if (dump_index_ < 0) {
      std::string message = "Fix tap 'dump': no dump with ID '" + settings_.dump_id + "'";
      error->all(FLERR, message.c_str());
    }
    // This dump is written by fix tap at jammed states only: push its own period
    // beyond any run (setup() also stops the write at the start of the run).
    output->every_dump[dump_index_] = INT_MAX;
  }

  // Mean grain mass and diameter of the group: the units of the energies.
  double local[3] = {0.0, 0.0, 0.0}, total[3];
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    local[0] += atom->rmass[i];
    local[1] += 2.0 * atom->radius[i];
    local[2] += 1.0;
  }
  MPI_Allreduce(local, total, 3, MPI_DOUBLE, MPI_SUM, world);
  grain_mass_ = total[0] / total[2];
  grain_diameter_ = total[1] / total[2];
}

/* ---------------------------------------------------------------------- */

void FixTap::setup(int)
{
  // Gravity is read here, after every fix's init() has run (fix gravity sets its
  // direction in init()).
  double g[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < modify->nfix; ++i)
    if (strcmp(modify->fix[i]->style, "gravity") == 0) {
      double gi[3];
      static_cast<FixGravity *>(modify->fix[i])->get_gravity(gi);
      for (int a = 0; a < 3; ++a) g[a] += gi[a];
    }
  try {
    gravity_ = tapcell::checked_gravity(g, domain->zperiodic, settings_.gravity);
  } catch (const tapcell::TapArgumentError &e) {
    error->all(FLERR, (std::string("Fix tap ") + e.what()).c_str());
  }
  for (int a = 0; a < 3; ++a) gravity_dir_[a] = g[a] / gravity_;
  // Height is measured against gravity from the lowest box face.
  floor_ = 0.0;
  for (int a = 0; a < 3; ++a)
    floor_ -= gravity_dir_[a] * (gravity_dir_[a] < 0.0 ? domain->boxlo[a] : domain->boxhi[a]);

  // The jam test in steps of this run's timestep (the *_time keywords converted).
  try {
    jam_ = tapcell::jam_steps(settings_, update->dt);
  } catch (const tapcell::TapArgumentError &e) {
    error->all(FLERR, (std::string("Fix tap: ") + e.what()).c_str());
  }
  cycle_.set_jam_steps(jam_);
  const double speed = tapcell::lift_speed(settings_.energy, gravity_, grain_diameter_);
  const double flight = tapcell::flight_time(speed, gravity_);
  const long flight_steps = static_cast<long>(ceil(flight / update->dt));
  if (flight_steps >= jam_.max_steps) {
    char message[256];
    snprintf(message, sizeof(message),
             "Fix tap 'max_steps' (%ld) must exceed the flight of %ld steps of a lift with "
             "'energy' %g", jam_.max_steps, flight_steps, settings_.energy);
    error->all(FLERR, message);
  }
  cycle_.set_flight_steps(flight_steps);
  report_timestep_margin(speed);
  if (comm->me == 0 && screen)
    fprintf(screen,
            "fix tap: dt %g s; lift %.4g m/s, flight %ld steps; jammed when KE < %g m g d_p "
            "for %ld steps (%.4g s), sampled every %ld steps (%.4g s); at most %ld steps "
            "(%.4g s) per tap\n",
            update->dt, speed, flight_steps, settings_.threshold, jam_.hold,
            jam_.hold * update->dt, jam_.every, jam_.every * update->dt, jam_.max_steps,
            jam_.max_steps * update->dt);

  if (dump_index_ >= 0) output->last_dump[dump_index_] = update->ntimestep;
  if (!table_ready_) open_table();

  wall_at_start_ = wall_at_last_record_ = wall_at_start_of_taps_ = MPI_Wtime();
  wall_in_fix_ = 0.0;
  steps_this_run_ = 0;
  taps_at_start_ = cycle_.taps_done();
  measure_energies();

  if (cycle_.finished()) {
    if (comm->me == 0 && screen)
      fprintf(screen, "fix tap: all %ld taps are done already; ending the run\n",
              settings_.taps);
    finish_run();
  } else if (cycle_.wants_lift_now()) {
    lift();
    cycle_.start_flight();
  }
}

// dt against the Rayleigh time and the Hertz contact time of an impact at the lift
// speed (the shorter of grain on grain and grain on wall), from the deck's
// youngsModulus and poissonsRatio of the first atom type; printed in screen and log.
void FixTap::report_timestep_margin(double lift_speed)
{
  dt_over_rayleigh_ = dt_over_hertz_ = 0.0;
  const int ntypes = atom->ntypes;
  Fix *youngs = modify->find_fix_property("youngsModulus", "property/global", "peratomtype",
                                          ntypes, 0, style, false);
  Fix *poisson = modify->find_fix_property("poissonsRatio", "property/global", "peratomtype",
                                           ntypes, 0, style, false);
  if (!youngs || !poisson) {
    if (comm->me == 0) error->warning(FLERR, "Fix tap: no youngsModulus/poissonsRatio "
                                      "property/global; the timestep's margin is not reported");
    return;
  }
  const double pi = 3.14159265358979323846;
  const double density =
      grain_mass_ / (pi / 6.0 * grain_diameter_ * grain_diameter_ * grain_diameter_);
  const tapcell::ContactTimes times = tapcell::contact_times(
      grain_diameter_, density, static_cast<FixPropertyGlobal *>(youngs)->compute_vector(0),
      static_cast<FixPropertyGlobal *>(poisson)->compute_vector(0), lift_speed);
  const double dt = update->dt;
  dt_over_rayleigh_ = dt / times.rayleigh;
  dt_over_hertz_ = dt / fmin(times.hertz_pair, times.hertz_wall);
  char message[512];
  snprintf(message, sizeof(message),
           "fix tap: timestep %g s = %.2f %% of the Rayleigh time %.4g s, %.2f %% of the Hertz "
           "contact time of an impact at the lift speed %.4g m/s (%.4g s grain on grain, "
           "%.4g s grain on wall)\n",
           dt, 100.0 * dt_over_rayleigh_, times.rayleigh, 100.0 * dt_over_hertz_, lift_speed,
           times.hertz_pair, times.hertz_wall);
  if (comm->me == 0) {
    if (screen) fputs(message, screen);
    if (logfile) fputs(message, logfile);
  }
}

/* ---------------------------------------------------------------------- */

void FixTap::end_of_step()
{
  const double entered = MPI_Wtime();
  advance_one_step();
  wall_in_fix_ += MPI_Wtime() - entered;
  ++steps_this_run_;
}

void FixTap::advance_one_step()
{
  // LIGGGHTS 3.8 restarts its clock at read_restart; the fix keeps its own.
  sim_time_ += update->dt;
  if (cycle_.needs_sample()) measure_energies();
  const tapcell::TapEvent event = cycle_.advance(ke_trans_);
  if (event == tapcell::TapEvent::None) return;

  const bool jammed = event == tapcell::TapEvent::Record;
  if (!jammed) {
    char message[256];
    snprintf(message, sizeof(message),
             "Fix tap: tap %ld did not jam within max_steps = %ld (KE per grain %g m g d_p); "
             "recording it as not jammed and going on",
             cycle_.recorded_tap(), jam_.max_steps, ke_trans_);
    error->warning(FLERR, message);
  }
  record(jammed);

  if (cycle_.finished()) {
    if (settings_.restart_every > 0) write_restart_file(cycle_.recorded_tap());
    finish_run();
    return;
  }
  lift();
  cycle_.start_flight();
  // Written after the lift, so that a resumed run continues with this very flight.
  if (settings_.restart_every > 0 && cycle_.taps_done() > 0 &&
      cycle_.taps_done() % settings_.restart_every == 0)
    write_restart_file(cycle_.recorded_tap());
}

/* ---------------------------------------------------------------------- */

void FixTap::post_run()
{
  // The fix's own cost, for the benchmark: its end_of_step (energy sums, the cycle,
  // and the records with their I/O) against the whole run loop.
  const double loop = MPI_Wtime() - wall_at_start_;
  if (comm->me == 0 && screen && steps_this_run_ > 0)
    fprintf(screen, "fix tap: %.3f s in fix tap over %ld steps (%.2f us per step, %.2f%% of "
            "the run)\n", wall_in_fix_, steps_this_run_, 1e6 * wall_in_fix_ / steps_this_run_,
            loop > 0 ? 100.0 * wall_in_fix_ / loop : 0.0);
  if (requested_quit_) {
    // Let the input script go on after the run that fix tap ended.
    SignalHandler::request_quit = false;
    requested_quit_ = false;
  } else if (!cycle_.finished() && comm->me == 0 && screen) {
    fprintf(screen, "fix tap: the run ended after %ld of %ld taps; a further run continues\n",
            cycle_.taps_done(), settings_.taps);
  }
  if (table_) fflush(table_);
}

/* ---------------------------------------------------------------------- */

void FixTap::measure_energies()
{
  double local[2] = {0.0, 0.0}, total[2];
  double **v = atom->v, **omega = atom->omega;
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    const double m = atom->rmass[i], r = atom->radius[i];
    local[0] += 0.5 * m * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    // Solid sphere: I = 2/5 m r^2.
    local[1] += 0.2 * m * r * r *
                (omega[i][0] * omega[i][0] + omega[i][1] * omega[i][1] +
                 omega[i][2] * omega[i][2]);
  }
  MPI_Allreduce(local, total, 2, MPI_DOUBLE, MPI_SUM, world);
  const double n = static_cast<double>(ngrains_);
  ke_trans_ = tapcell::energy_in_mgd(total[0] / n, grain_mass_, gravity_, grain_diameter_);
  ke_rot_ = tapcell::energy_in_mgd(total[1] / n, grain_mass_, gravity_, grain_diameter_);
}

void FixTap::measure_height(double &height, double &top)
{
  double local_sum = 0.0, local_top = -1.0e300;
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    const double up = -(x[i][0] * gravity_dir_[0] + x[i][1] * gravity_dir_[1] +
                        x[i][2] * gravity_dir_[2]) - floor_;
    local_sum += up;
    if (up + atom->radius[i] > local_top) local_top = up + atom->radius[i];
  }
  double sum, max_top;
  MPI_Allreduce(&local_sum, &sum, 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&local_top, &max_top, 1, MPI_DOUBLE, MPI_MAX, world);
  // A packing of uniform density from the floor to H has its mean centre height at
  // H/2; twice the mean is a height that one grain on top cannot change much.
  height = 2.0 * (sum / static_cast<double>(ngrains_)) / grain_diameter_;
  top = max_top / grain_diameter_;
}

void FixTap::lift()
{
  const double speed = tapcell::lift_speed(settings_.energy, gravity_, grain_diameter_);
  double **v = atom->v, **omega = atom->omega;
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    // A rigid lift: every grain gets the same upward velocity and no spin.
    for (int a = 0; a < 3; ++a) {
      v[i][a] = -speed * gravity_dir_[a];
      omega[i][a] = 0.0;
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixTap::record(bool jammed)
{
  double height, top;
  measure_height(height, top);

  std::vector<double> values;
  for (size_t k = 0; k < computes_.size(); ++k) {
    Compute *compute = computes_[k];
    // Invoked here directly: the jammed state is reached at no predictable step.
    if (compute->vector_flag) {
      compute->compute_vector();
      compute->invoked_flag |= INVOKED_VECTOR;
      for (int j = 0; j < compute->size_vector; ++j) values.push_back(compute->vector[j]);
    } else {
      values.push_back(compute->compute_scalar());
      compute->invoked_flag |= INVOKED_SCALAR;
    }
  }

  const double now = MPI_Wtime();
  const double wall = now - wall_at_last_record_;
  wall_at_last_record_ = now;
  const long tap = cycle_.recorded_tap();

  if (comm->me == 0) {
    if (table_) {
      fprintf(table_, "%ld " BIGINT_FORMAT " %.10g %d %ld %.8g %.8g %.6g %.6g %.4g", tap,
              update->ntimestep, sim_time_, jammed ? 1 : 0,
              cycle_.steps_in_tap(), height, top, ke_trans_, ke_rot_, wall);
      for (size_t k = 0; k < values.size(); ++k) fprintf(table_, " %.10g", values[k]);
      fprintf(table_, "\n");
      if (fflush(table_) != 0 || ferror(table_)) {
        std::string message = "Fix tap 'file': writing " + settings_.file +
                              " failed (no space left on the device?); its rows up to tap " +
                              std::to_string(tap - 1) + " are kept";
        error->one(FLERR, message.c_str());
      }
    }
    if (screen) {
      // Time left from the mean of this run's taps (the initial settle excluded).
      if (tap == 0 || cycle_.taps_done() == taps_at_start_) {
        wall_at_start_of_taps_ = now;
        taps_at_start_ = cycle_.taps_done();
      }
      const long done_here = cycle_.taps_done() - taps_at_start_;
      const long left = settings_.taps - cycle_.taps_done();
      const double per_tap = done_here > 0 ? (now - wall_at_start_of_taps_) / done_here : wall;
      fprintf(screen,
              "fix tap: tap %ld of %ld %s at step " BIGINT_FORMAT
              " after %ld steps: height %.3f d_p, KE %.2e m g d_p, %.1f s wall, ~%.0f s left\n",
              tap, settings_.taps, jammed ? "jammed" : "NOT jammed", update->ntimestep,
              cycle_.steps_in_tap(), height, ke_trans_, wall, per_tap * left);
    }
  }

  if (dump_index_ >= 0) {
    // Computes used by the dump must be evaluated for this step.
    modify->clearstep_compute();
    output->dump[dump_index_]->write();
    output->last_dump[dump_index_] = update->ntimestep;
    modify->addstep_compute(update->ntimestep + 1);
  }
  // The dump's own writes go unchecked in LIGGGHTS: a file system with no byte left has
  // cut one of this tap's writes short.  End the run while the restart is intact.
  if (comm->me == 0 && !settings_.file.empty() && tapcell::available_bytes(settings_.file) == 0.0) {
    std::string message = "Fix tap: the disk of " + settings_.file + " is full after tap " +
                          std::to_string(tap) + "; the run ends, its last restart file is kept";
    error->one(FLERR, message.c_str());
  }
}

/* ---------------------------------------------------------------------- */

void FixTap::open_table()
{
  table_ready_ = true;
  if (comm->me != 0 || settings_.file.empty()) return;
  const bool resumed = cycle_.recorded_tap() >= 0;
  std::ifstream existing(settings_.file.c_str());
  if (resumed && existing.good()) {
    existing.close();
    keep_table_rows_up_to(cycle_.recorded_tap());
    keep_dump_frames_up_to(update->ntimestep);
    table_ = fopen(settings_.file.c_str(), "a");
  } else {
    table_ = fopen(settings_.file.c_str(), "w");
    if (table_) write_table_header();
  }
  if (!table_) {
    std::string message = "Fix tap 'file': cannot open '" + settings_.file + "' for writing";
    error->one(FLERR, message.c_str());
  }
}

void FixTap::write_table_header()
{
  fprintf(table_,
          "# fix tap %s: one row per jammed state; height and top in d_p, energies per grain "
          "in m g d_p, time in s since the fix started, wall = wall-clock seconds of the tap\n",
          id);
  // A compute that describes its vector's layout says it here, before the column names.
  for (size_t k = 0; k < settings_.computes.size(); ++k) {
    int icompute = modify->find_compute(settings_.computes[k].c_str());
    const tapcell::DescribedVector *described =
        icompute >= 0 ? dynamic_cast<const tapcell::DescribedVector *>(modify->compute[icompute])
                      : NULL;
    if (described)
      fprintf(table_, "# layout c_%s: %s\n", settings_.computes[k].c_str(),
              described->vector_layout().c_str());
  }
  fprintf(table_, "tap step time jammed steps height top ke_trans ke_rot wall");
  for (size_t k = 0; k < settings_.computes.size(); ++k) {
    int icompute = modify->find_compute(settings_.computes[k].c_str());
    Compute *compute = icompute >= 0 ? modify->compute[icompute] : NULL;
    if (compute && compute->vector_flag) {
      for (int j = 1; j <= compute->size_vector; ++j)
        fprintf(table_, " c_%s[%d]", settings_.computes[k].c_str(), j);
    } else {
      fprintf(table_, " c_%s", settings_.computes[k].c_str());
    }
  }
  fprintf(table_, "\n");
  fflush(table_);
}

// A resumed run repeats the taps after its restart point: drop their rows first,
// so that the table has every tap exactly once.
void FixTap::keep_table_rows_up_to(long tap)
{
  // A table that does not hold the taps up to the restart's, once each in order, is
  // another run's or a damaged one: appending to it would hide the gap.
  std::ifstream check(settings_.file.c_str());
  const std::string wrong = tapcell::table_rows_error(check, tap);
  check.close();
  if (!wrong.empty()) {
    std::string message = "Fix tap 'file': cannot resume from tap " + std::to_string(tap) +
                          ": " + settings_.file + ", " + wrong + " (nothing was written)";
    error->one(FLERR, message.c_str());
  }
  std::ifstream in(settings_.file.c_str());
  std::ostringstream kept;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    long row_tap;
    if (!(words >> row_tap) || row_tap <= tap) kept << line << '\n';
  }
  in.close();
  // Written beside the table and renamed over it: a kill or a full disk here keeps the
  // whole old table (its extra rows are dropped again at the next resume).
  const std::string partial = settings_.file + ".partial";
  std::ofstream out(partial.c_str(), std::ios::trunc);
  out << kept.str();
  out.close();
  if (!out || rename(partial.c_str(), settings_.file.c_str()) != 0) {
    remove(partial.c_str());
    std::string message = "Fix tap 'file': cannot write '" + partial +
                          "' to drop the rows after tap " + std::to_string(tap) +
                          " (the table is unchanged)";
    error->one(FLERR, message.c_str());
  }
}

// The same for the dump: frames written after the restart point belong to a tap that
// the resumed run makes again (the dump appends, O_APPEND, so cutting the file here is
// enough).  A dump with one file per frame ('*' in its name) is left alone.
void FixTap::keep_dump_frames_up_to(bigint step)
{
  if (dump_index_ < 0) return;
  const std::string name = tapcell::access::dump_filename(output->dump[dump_index_]);
  if (name.find('*') != std::string::npos) return;
  std::ifstream in(name.c_str(), std::ios::binary);
  if (!in.good()) return;
  const long long cut = tapcell::dump_cut_offset(in, static_cast<long long>(step));
  in.close();
  if (cut < 0) return;
  if (truncate(name.c_str(), static_cast<off_t>(cut)) != 0) {
    std::string message = "Fix tap 'dump': cannot drop the frames after step " +
                          std::to_string(static_cast<long long>(step)) + " from " + name;
    error->one(FLERR, message.c_str());
  }
  if (screen)
    fprintf(screen, "fix tap: dropped the frames after step " BIGINT_FORMAT " from %s\n",
            step, name.c_str());
}

void FixTap::write_restart_file(long tap)
{
  const std::string name = tapcell::restart_file_name(settings_.restart_file, tap);
  // Written beside and renamed over the old file (restart_record.h): a run killed
  // while writing keeps the previous restart instead of a truncated one.
  const std::string partial = tapcell::partial_path(name);
  // Grains are wrapped into the periodic box only when neighbour lists are rebuilt, so
  // between rebuilds one can sit just outside it, and read_restart then fails with "Did
  // not assign all atoms correctly".  The file gets wrapped positions; the run keeps its
  // own, which its neighbour lists and ghost atoms refer to.
  const int nlocal = atom->nlocal;
  std::vector<double> unwrapped(3 * static_cast<size_t>(nlocal));
  std::vector<tagint> image(atom->image, atom->image + nlocal);
  for (int i = 0; i < nlocal; ++i) {
    for (int k = 0; k < 3; ++k) unwrapped[3 * i + k] = atom->x[i][k];
    domain->remap(atom->x[i], atom->image[i]);
  }
  if (comm->me == 0) tapcell::make_room_for(name);
  const double previous = tapcell::file_bytes(name);
  // Without a previous file, about 400 bytes per grain (measured: 360 at 276 grains).
  const double needed = previous > 0.0 ? previous : 400.0 * static_cast<double>(atom->natoms);
  const std::string kept = previous > 0.0 ? "the previous restart " + name + " is kept"
                                          : "no restart file was written yet";
  int room = 1;
  if (comm->me == 0)
    room = tapcell::disk_has_room(tapcell::available_bytes(name), needed) ? 1 : 0;
  MPI_Bcast(&room, 1, MPI_INT, 0, world);
  if (!room)
    error->all(FLERR, ("Fix tap: no room for restart file " + name + " (no space left on " +
                       "the device?); " + kept).c_str());
  WriteRestart writer(lmp);
  std::vector<char> path(partial.begin(), partial.end());
  path.push_back('\0');
  writer.write(&path[0]);
  int whole = 1;
  if (comm->me == 0) whole = tapcell::seal_partial(name, tap, previous) ? 1 : 0;
  MPI_Bcast(&whole, 1, MPI_INT, 0, world);
  if (!whole)
    error->all(FLERR, ("Fix tap: writing restart file " + partial + " failed (no space " +
                       "left on the device?); " + kept).c_str());
  for (int i = 0; i < nlocal; ++i) {
    for (int k = 0; k < 3; ++k) atom->x[i][k] = unwrapped[3 * i + k];
    atom->image[i] = image[i];
  }
  if (comm->me == 0 && !tapcell::install_restart(name, previous))
    error->one(FLERR, ("fix tap: cannot rename restart file " + partial + " to " + name).c_str());
  MPI_Barrier(world);   // the file is in place before any rank goes on
  if (comm->me == 0 && screen) fprintf(screen, "fix tap: wrote restart %s\n", name.c_str());
}

void FixTap::finish_run()
{
  // LIGGGHTS 3.8 has no fix halt.  Its own signal handling ends the run loop after
  // the current step when request_quit is set; post_run() clears the flag again so
  // that the input script continues with the command after `run`.
  if (!SignalHandler::request_quit) {
    SignalHandler::request_quit = true;
    requested_quit_ = true;
  }
  if (comm->me == 0 && screen)
    fprintf(screen, "fix tap: %ld taps done; ending the run\n", cycle_.taps_done());
}

/* ---------------------------------------------------------------------- */

double FixTap::compute_vector(int n)
{
  switch (n) {
    case TAPS_DONE: return static_cast<double>(cycle_.taps_done());
    case PHASE: return static_cast<double>(static_cast<int>(cycle_.phase()));
    case STEPS_IN_TAP: return static_cast<double>(cycle_.steps_in_tap());
    case KE_TRANS:
    case KE_ROT:
      measure_energies();   // the cycle samples only every few steps
      return n == KE_TRANS ? ke_trans_ : ke_rot_;
    case HEIGHT:
    case TOP: {
      double height, top;
      measure_height(height, top);
      return n == HEIGHT ? height : top;
    }
    case LAST_RECORDED: return static_cast<double>(cycle_.recorded_tap());
    case DT_OVER_RAYLEIGH: return dt_over_rayleigh_;
    case DT_OVER_HERTZ: return dt_over_hertz_;
  }
  return 0.0;
}

/* ---------------------------------------------------------------------- */

void FixTap::write_restart(FILE *fp)
{
  const int n = tapcell::TapCycle::kStateSize + 1;
  double state[n];
  cycle_.save(state);
  state[n - 1] = sim_time_;
  if (comm->me == 0) {
    int size = n * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(state, sizeof(double), n, fp);
  }
}

void FixTap::restart(char *buf)
{
  const double *state = reinterpret_cast<double *>(buf);
  cycle_.load(state);
  sim_time_ = state[tapcell::TapCycle::kStateSize];
}
