#pragma once
// The reference artefact of the interim checks (ISO 10360-style "interim check" between two
// calibrations): a flat plate carrying a circular plateau, the step, machined to a certified
// height above the flat around it. The simulator renders it as a rivet scene, so the core
// measures it exactly as it measures a rivet head:
//
//   measured quantity = the core's head mean height, i.e. the mean over the plateau's crossings
//   of their height relative to the plane fitted on the flat's crossings (the skin reference).
//
// The plateau is planar and parallel to the flat (no tilt, no dome, no impact mark), so that
// mean is the step height itself wherever the crossings fall: the quantity is well defined and
// does not depend on the sampling. A narrow relief groove turns the step's rim (as a grinder
// leaves it on a real step gauge); it plays the part of a rivet's countersink ring, which is what
// the core's head finder looks for. Both surfaces are diffuse (a bead-blasted ceramic plate), so
// the frame has none of raw aluminium's glitter: the check judges the head, not the finish.
#include <string>

#include "core/sim/scene.h"

namespace rivet::sim {

// The certificate of one physical artefact.
struct StepArtefact {
  std::string id = "SIM-STEP-100";        // the artefact's serial number
  double certified_height_um = 100.0;     // step height, plateau above flat
  double certified_uncertainty_um = 0.5;  // expanded, k = 2
  double plateau_diameter_mm = 6.0;
  double groove_width_um = 100.0;  // relief groove turning the plateau's rim
  double groove_depth_um = 40.0;   // below the flat
  std::string Check() const;
};

// The artefact as a scene on the nominal device: the plateau at the frame centre, offset by
// (offset_u_mm, offset_v_mm) as the operator places it, and `seed` for the sensor noise.
Scene StepArtefactScene(const StepArtefact& artefact, double offset_u_mm = 0.0, double offset_v_mm = 0.0,
                        std::uint64_t seed = 1);

}  // namespace rivet::sim
