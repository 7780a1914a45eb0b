/* tapcell: fix tap, lift-and-release tapping of a granular packing.

   fix ID group tap energy E taps S [keyword value ...]

   See fix_tap/fix_tap.txt for the full syntax.  The physics and the tap cycle are
   in tap_logic.h; this class is the LIGGGHTS glue. */

#ifdef FIX_CLASS

FixStyle(tap,FixTap)

#else

#ifndef LMP_FIX_TAP_H
#define LMP_FIX_TAP_H

#include <stdio.h>

#include <string>
#include <vector>

#include "fix.h"
#include "tap_logic.h"

namespace LAMMPS_NS {

class FixTap : public Fix {
 public:
  FixTap(class LAMMPS *, int, char **);
  ~FixTap();
  int setmask();
  void init();
  void setup(int);
  void end_of_step();
  void post_run();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  tapcell::TapSettings settings_;
  tapcell::TapCycle cycle_;
  tapcell::JamSteps jam_;   // the jam test in steps of the run's timestep (setup)

  double gravity_;          // |g|, m/s^2
  double gravity_dir_[3];   // unit vector of g
  double grain_mass_;       // mean mass of the group's grains
  double grain_diameter_;   // mean diameter of the group's grains
  double floor_;            // height origin: lower box bound along g
  bigint ngrains_;

  double sim_time_;         // simulated time since the fix started, s (kept over restarts)
  double ke_trans_;         // translational KE per grain, m g d_p (this step)
  double ke_rot_;           // rotational KE per grain, m g d_p (reported only)
  double dt_over_rayleigh_; // the timestep's margin (setup; 0 if not known)
  double dt_over_hertz_;

  std::vector<class Compute *> computes_;
  int dump_index_;          // index in output->dump, -1 if none
  FILE *table_;             // per-tap table (rank 0 only)
  bool table_ready_;
  bool requested_quit_;     // this fix set SignalHandler::request_quit
  double wall_at_last_record_;
  double wall_at_start_;
  double wall_at_start_of_taps_;  // for the time-left estimate
  double wall_in_fix_;      // wall time spent in end_of_step during this run
  long steps_this_run_;
  long taps_at_start_;

  void advance_one_step();
  void measure_energies();
  void measure_height(double &height, double &top);
  void lift();
  void report_timestep_margin(double lift_speed);
  void record(bool jammed);
  void open_table();
  void write_table_header();
  void keep_table_rows_up_to(long tap);
  void keep_dump_frames_up_to(bigint step);
  void write_restart_file(long tap);
  void finish_run();
};

}  // namespace LAMMPS_NS

#endif
#endif
