// Mobility of a model: Grübler's count against the numerical degrees of freedom.
//
//   dof_grubler = ngc − ncn,     dof_rank = ngc − rank Φ_q   at an assembled pose.
//
// Planar loops written in 3D, parallel axes and mechanisms like Bricard's make rows of Φ_q
// linearly dependent (redundant); at singular poses (a four-bar's collinear position) the rank
// drops further. The rank is taken with a singular-value threshold on Φ_q with unit-norm rows and
// rotation columns scaled by the characteristic length L (so that the threshold is unit-free). The
// *generic* rank is the largest found at the assembled zero pose and at a few assembled poses
// nearby (deterministic perturbations, then assembly); the zero pose is singular when its rank is
// below that. Redundant rows are named by processing the rows in model order (tree joints, then
// loops, then couplings) and calling a row redundant when it lies in the span of those before it.
#pragma once

#include <map>
#include <string>

#include <string>
#include <vector>

#include "model/model.hpp"
#include "solver/assembly.hpp"

namespace loopsim {

struct MobilityOptions {
  // The starting pose of assembly: tree joint values (rad or m) by name, the others at zero.
  std::map<std::string, double> pose;
  int samples = 4;              // assembled poses near the zero pose
  double perturbation = 0.1;    // rad, and ×L metres, per coordinate
  double rank_tolerance = 1e-8; // a row is redundant when its squared distance from the span of
                                // the rows before it is ≤ tol (rows of unit norm): distance 1e-4
  AssemblyOptions assembly;     // of the zero pose and of the samples
};

struct MobilityReport {
  int ngc = 0, ncn = 0, dof_grubler = 0;
  bool closed_at_zero = false;     // the file's zero pose satisfies Φ already
  double zero_pose_residual = 0.0; // max |Φ_i| at the file's zero pose
  AssemblyResult assembly;         // from the zero pose
  int rank_at_zero = 0, dof_at_zero = 0;
  int rank = 0, dof_rank = 0;      // generic
  bool singular_at_zero = false;
  std::vector<int> redundant_rows; // at the generic pose
  VecX q_zero;                     // assembled zero pose
};

// Rank of Φ_q at q (scaled as above); redundant rows in model order when `redundant` is given.
int constraint_rank(const Model& model, const VecX& q, double tolerance, std::vector<int>* redundant = nullptr);

// The generic rank near an assembled pose q: the largest rank of Φ_q at q and at a few assembled
// poses nearby; redundant rows (model order) are those at the pose of that rank.
struct GenericRank {
  int rank_at_q = 0;
  int rank = 0;
  std::vector<int> redundant_rows;
  VecX q_generic;
};
GenericRank generic_rank(const Model& model, const VecX& q, const MobilityOptions& options = {});

// Throws InputError naming the worst constraint when the zero pose cannot be assembled.
MobilityReport analyze_mobility(const Model& model, const MobilityOptions& options = {});

}  // namespace loopsim
