#include "core/sim/artefact.h"

namespace rivet::sim {

std::string StepArtefact::Check() const {
  if (id.empty()) return "artefact id is empty";
  if (!(certified_height_um > 0.0 && certified_height_um < 250.0))
    return "artefact certified_height_um must be in (0, 250) (within the blue grid's unambiguous range)";
  if (!(certified_uncertainty_um >= 0.0)) return "artefact certified_uncertainty_um must be >= 0";
  if (!(plateau_diameter_mm >= 4.5 && plateau_diameter_mm <= 8.0))
    return "artefact plateau_diameter_mm must be in [4.5, 8] (a rivet head's size, which the core looks for)";
  if (!(groove_width_um > 0.0 && groove_width_um <= 500.0))
    return "artefact groove_width_um must be in (0, 500]";
  if (!(groove_depth_um >= 0.0)) return "artefact groove_depth_um must be >= 0";
  return {};
}

Scene StepArtefactScene(const StepArtefact& artefact, double offset_u_mm, double offset_v_mm,
                        std::uint64_t seed) {
  Scene scene;
  scene.name = "step_artefact";
  scene.seed = seed;
  scene.rivet.present = true;
  scene.rivet.centre_u_mm = offset_u_mm;
  scene.rivet.centre_v_mm = offset_v_mm;
  scene.rivet.diameter_mm = artefact.plateau_diameter_mm;
  scene.rivet.height_um = artefact.certified_height_um;
  scene.rivet.tilt_deg = 0.0;
  scene.rivet.dome_um = 0.0;
  scene.rivet.ring_width_um = artefact.groove_width_um;
  scene.rivet.ring_depth_um = artefact.groove_depth_um;
  scene.rivet.impact_mark_diameter_mm = 0.0;
  scene.appearance.skin_finish = Finish::kPaint;
  scene.appearance.head_finish = Finish::kPaint;
  return scene;
}

}  // namespace rivet::sim
