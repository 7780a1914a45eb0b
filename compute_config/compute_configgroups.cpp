/* tapcell: compute configgroups.  The geometry is in config_geometry.cpp; this file
   gathers the in-plane candidates of every grain and reduces the results. */

#include "compute_configgroups.h"

#include <math.h>
#include <mpi.h>
#include <string.h>

#include <algorithm>
#include <string>

#include "atom.h"
#include "comm.h"
#include "config_geometry.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "memory.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace {

enum Column { CONFIG, GROUP, SIDE, AREA_SI, AREA_DP2, NEIGHBOURS, NCOLUMNS };

tapcell::ConfigSettings parse_settings(Error *error, int iarg, int narg, char **arg)
{
  std::vector<std::string> args(arg + iarg, arg + narg);
  try {
    return tapcell::parse_config_arguments(args);
  } catch (const tapcell::ConfigArgumentError &e) {
    std::string message = std::string("Illegal compute configgroups command: ") + e.what();
    error->all(FLERR, message.c_str());
  }
  return tapcell::ConfigSettings();
}

}  // namespace

ComputeConfigGroups::ComputeConfigGroups(LAMMPS *lmp, int &iarg, int narg, char **arg)
    : Compute(lmp, iarg, narg, arg),
      settings_(parse_settings(error, iarg, narg, arg)),
      dp_(0.0), nmax_(0), result_(NULL)
{
  if (!atom->radius_flag)
    error->all(FLERR, "Compute configgroups requires atom_style granular (radius)");
  peratom_flag = 1;
  size_peratom_cols = NCOLUMNS;
  vector_flag = 1;
  size_vector = tapcell::VectorLayout::size(settings_.stripes,
                                            static_cast<int>(settings_.xranges.size()));
  extvector = 0;
  vector = new double[size_vector];
  for (int k = 0; k < size_vector; ++k) vector[k] = 0.0;
  if (!settings_.have_walls) {
    settings_.yfront = domain->boxlo[1];
    settings_.yrear = domain->boxhi[1];
  }
  try {
    tapcell::check_against_box(settings_, domain->boxlo[0], domain->boxhi[0],
                               domain->boxlo[1], domain->boxhi[1]);
  } catch (const tapcell::ConfigArgumentError &e) {
    error->all(FLERR, (std::string("Illegal compute configgroups command: ") + e.what()).c_str());
  }
}

ComputeConfigGroups::~ComputeConfigGroups()
{
  memory->destroy(result_);
  delete[] vector;
}

void ComputeConfigGroups::init()
{
  double local[2] = {0.0, 0.0}, total[2];
  for (int i = 0; i < atom->nlocal; ++i)
    if (atom->mask[i] & groupbit) {
      local[0] += 2.0 * atom->radius[i];
      local[1] += 1.0;
    }
  MPI_Allreduce(local, total, 2, MPI_DOUBLE, MPI_SUM, world);
  if (total[1] == 0.0) {
    std::string message = std::string("Compute configgroups group '") + group->names[igroup] +
                          "' has no grains";
    error->all(FLERR, message.c_str());
  }
  dp_ = total[0] / total[1];
}

double ComputeConfigGroups::wrapped_x(double x) const
{
  // Ghost images lie outside the box; the x-ranges are given inside it.
  return tapcell::wrap_into_cell(x, domain->boxlo[0], domain->xprd);
}

double ComputeConfigGroups::rear_wall_at(double x) const
{
  // The last matching step wins, so that later keywords refine earlier ones.
  const double wrapped = wrapped_x(x);
  double yrear = settings_.yrear;
  for (size_t k = 0; k < settings_.rear_steps.size(); ++k)
    if (settings_.rear_steps[k].range.contains(wrapped)) yrear = settings_.rear_steps[k].yrear;
  return yrear;
}

void ComputeConfigGroups::check_ghost_cutoff()
{
  // Ghost atoms must cover every candidate within `reach`; LIGGGHTS 3.8 sets the
  // ghost cut-off with `communicate single vel yes cutoff C`.
  const double needed = settings_.reach * dp_;
  if (comm->cutghost[0] < needed || comm->cutghost[2] < needed) {
    char message[256];
    snprintf(message, sizeof(message),
             "Compute configgroups needs ghost atoms within reach = %g d_p = %g m, the ghost "
             "cut-off is %g m: use 'communicate single vel yes cutoff %g'",
             settings_.reach, needed, std::min(comm->cutghost[0], comm->cutghost[2]),
             1.05 * needed);
    error->all(FLERR, message);
  }
}

void ComputeConfigGroups::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  check_ghost_cutoff();
  const int nlocal = atom->nlocal, nall = atom->nlocal + atom->nghost;
  if (atom->nmax > nmax_) {
    memory->destroy(result_);
    nmax_ = atom->nmax;
    memory->create(result_, nmax_, NCOLUMNS, "configgroups:result");
    array_atom = result_;
  }
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  const int *tag = atom->tag;

  // Side of every grain, ghosts included: the nearer wall, split at the mid-plane
  // of the local gap (the rear wall may be stepped).
  side_.assign(nall, 0);
  touching_.assign(nlocal, 0);
  const double touch = settings_.touch * dp_;
  for (int i = 0; i < nall; ++i) {
    if (!(mask[i] & groupbit)) continue;
    const double yrear = rear_wall_at(x[i][0]);
    side_[i] = x[i][1] > 0.5 * (settings_.yfront + yrear) ? 1 : 0;
    if (i < nlocal)
      touching_[i] = (x[i][1] - radius[i] - settings_.yfront <= touch) ||
                     (yrear - x[i][1] - radius[i] <= touch);
  }

  // Candidates among local and ghost grains of the group, in the x-z plane.
  std::vector<tapcell::Point2> positions;
  std::vector<int> tags, atoms, index_of(nall, -1);
  for (int i = 0; i < nall; ++i) {
    if (!(mask[i] & groupbit)) continue;
    index_of[i] = static_cast<int>(atoms.size());
    atoms.push_back(i);
    positions.push_back({x[i][0], x[i][2]});
    tags.push_back(tag[i]);
  }
  const tapcell::CandidateFinder finder(positions, tags, settings_.reach * dp_);

  std::vector<tapcell::Candidate> candidates;
  std::vector<tapcell::Point2> points;
  std::vector<int> sides;
  for (int i = 0; i < nlocal; ++i) {
    for (int c = 0; c < NCOLUMNS; ++c) result_[i][c] = 0.0;
    if (!(mask[i] & groupbit)) continue;
    result_[i][SIDE] = side_[i];
    finder.find(index_of[i], candidates);
    points.resize(candidates.size());
    for (size_t k = 0; k < candidates.size(); ++k)
      points[k] = {candidates[k].dx / dp_, candidates[k].dz / dp_};
    const tapcell::VoronoiCell cell =
        tapcell::voronoi_cell(points, settings_.reach, settings_.min_edge);
    if (!cell.closed) continue;
    result_[i][AREA_DP2] = cell.area;
    result_[i][AREA_SI] = cell.area * dp_ * dp_;
    result_[i][NEIGHBOURS] = static_cast<double>(cell.neighbours.size());
    sides.clear();
    for (size_t k = 0; k < cell.neighbours.size(); ++k)
      sides.push_back(side_[atoms[candidates[cell.neighbours[k]].index]]);
    const int configuration = tapcell::classify(side_[i], sides);
    result_[i][CONFIG] = configuration;
    result_[i][GROUP] = tapcell::group_of_configuration(configuration);
  }
}

void ComputeConfigGroups::compute_vector()
{
  invoked_vector = update->ntimestep;
  if (invoked_peratom != update->ntimestep) compute_peratom();

  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  double **x = atom->x;

  // Height range of the group, for the horizontal stripes.
  double zlo = 1e300, zhi = -1e300;
  for (int i = 0; i < nlocal; ++i)
    if (mask[i] & groupbit) {
      zlo = std::min(zlo, x[i][2]);
      zhi = std::max(zhi, x[i][2]);
    }
  double zrange[2] = {-zlo, zhi}, zall[2];
  MPI_Allreduce(zrange, zall, 2, MPI_DOUBLE, MPI_MAX, world);
  zlo = -zall[0];
  zhi = zall[1];

  // Local sums in the vector's own layout (counts and area sums), reduced once.
  const int nstripes = settings_.stripes, nranges = static_cast<int>(settings_.xranges.size());
  std::vector<double> sums(size_vector, 0.0), total(size_vector, 0.0);
  typedef tapcell::VectorLayout V;
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    sums[V::kGrains] += 1.0;
    sums[V::kRearFraction] += result_[i][SIDE];                   // counted, then divided
    sums[V::kTouchingNeither] += touching_[i] ? 0.0 : 1.0;
    const int g = static_cast<int>(result_[i][GROUP]);
    if (g == 0) continue;
    const double area = result_[i][AREA_DP2];
    sums[V::kClassified] += 1.0;
    sums[V::kRho + g] += 1.0;
    sums[V::kArea + g] += area;
    int s = zhi > zlo ? static_cast<int>(nstripes * (x[i][2] - zlo) / (zhi - zlo)) : 0;
    s = std::min(nstripes - 1, std::max(0, s));
    const int so = V::stripe(s);
    sums[so + V::kClassified] += 1.0;
    sums[so + V::kRho + g] += 1.0;
    const double xw = wrapped_x(x[i][0]);
    for (int r = 0; r < nranges; ++r) {
      if (!settings_.xranges[r].contains(xw)) continue;
      const int ro = V::range(nstripes, r);
      sums[ro + V::kClassified] += 1.0;
      sums[ro + V::kRho + g] += 1.0;
      sums[ro + V::kArea + g] += area;
    }
  }
  MPI_Allreduce(&sums[0], &total[0], size_vector, MPI_DOUBLE, MPI_SUM, world);

  // Counts -> fractions, area sums -> means.
  auto finish = [&](int offset, bool with_areas) {
    const double n = total[offset + V::kClassified];
    vector[offset + V::kClassified] = n;
    for (int g = 1; g <= 5; ++g) {
      const double count = total[offset + V::kRho + g];
      vector[offset + V::kRho + g] = n > 0 ? count / n : 0.0;
      if (with_areas)
        vector[offset + V::kArea + g] = count > 0 ? total[offset + V::kArea + g] / count : 0.0;
    }
  };
  finish(0, true);
  const double grains = total[V::kGrains];
  vector[V::kRearFraction] = grains > 0 ? total[V::kRearFraction] / grains : 0.0;
  vector[V::kTouchingNeither] = grains > 0 ? total[V::kTouchingNeither] / grains : 0.0;
  vector[V::kGrains] = grains;
  for (int s = 0; s < nstripes; ++s) finish(V::stripe(s), false);
  for (int r = 0; r < nranges; ++r) finish(V::range(nstripes, r), true);
}

std::string ComputeConfigGroups::vector_layout() const
{
  return tapcell::VectorLayout::describe(settings_.stripes,
                                         static_cast<int>(settings_.xranges.size()));
}

/* ---------------------------------------------------------------------- */

double ComputeConfigGroups::memory_usage()
{
  return static_cast<double>(nmax_) * NCOLUMNS * sizeof(double);
}
