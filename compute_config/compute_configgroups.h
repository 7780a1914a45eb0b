/* tapcell: compute configgroups, the configuration and in-plane Voronoi
   classification of every grain (paper: "Introduction of configuration groups").

   compute ID group configgroups [walls yfront yrear] [rear xlo xhi yrear]...
       [touch t] [reach r] [min_edge e] [stripes n] [xrange xlo xhi]...

   See compute_config/compute_configgroups.txt.  The geometry is in
   config_geometry.h, the arguments in config_settings.h. */

#ifdef COMPUTE_CLASS

ComputeStyle(configgroups,ComputeConfigGroups)

#else

#ifndef LMP_COMPUTE_CONFIGGROUPS_H
#define LMP_COMPUTE_CONFIGGROUPS_H

#include <vector>

#include "compute.h"
#include "config_settings.h"
#include "described_vector.h"

namespace LAMMPS_NS {

class ComputeConfigGroups : public Compute, public tapcell::DescribedVector {
 public:
  ComputeConfigGroups(class LAMMPS *, int &, int, char **);
  ~ComputeConfigGroups();
  void init();
  void compute_peratom();
  void compute_vector();
  double memory_usage();
  std::string vector_layout() const;

 private:
  tapcell::ConfigSettings settings_;
  double dp_;                 // mean grain diameter of the group, m
  int nmax_;
  double **result_;           // per-atom: config, group, side, area m^2, area d_p^2, neighbours
  std::vector<int> side_;     // 0 front, 1 rear, for local and ghost atoms
  std::vector<int> touching_; // 1 if touching a wall (local atoms)

  double wrapped_x(double x) const;
  double rear_wall_at(double x) const;
  void check_ghost_cutoff();
};

}  // namespace LAMMPS_NS

#endif
#endif
