#include "api/capability_conversion.h"

namespace rivet::api {
namespace {

void ToProto(const core::IndexEstimate& index, rivet::v1::CapabilityIndex* m) {
  m->set_value(index.value);
  m->set_lower(index.lower);
  m->set_upper(index.upper);
}

}  // namespace

void ToProto(const core::Capability& c, rivet::v1::Capability* m) {
  m->set_sample_size(c.sample_size);
  m->set_lower_limit_um(c.limits.lower_um);
  m->set_upper_limit_um(c.limits.upper_um);
  m->set_mean_um(c.mean_um);
  m->set_overall_sigma_um(c.overall_sigma_um);
  m->set_within_sigma_um(c.within_sigma_um);
  m->set_within_method(c.within_method == core::WithinSigmaMethod::kPooledSubgroups
                           ? rivet::v1::Capability::POOLED_SUBGROUPS
                           : rivet::v1::Capability::MOVING_RANGE);
  m->set_subgroup_count(c.subgroup_count);
  m->set_within_degrees_of_freedom(c.within_degrees_of_freedom);
  m->set_confidence_level(c.confidence_level);
  // An index that cannot be computed is left unset, never sent as 0.
  if (c.pp.defined) ToProto(c.pp, m->mutable_pp());
  if (c.ppk.defined) ToProto(c.ppk, m->mutable_ppk());
  if (c.cp.defined) ToProto(c.cp, m->mutable_cp());
  if (c.cpk.defined) ToProto(c.cpk, m->mutable_cpk());
  if (c.normality.defined) {
    m->mutable_normality()->set_a_squared(c.normality.a_squared);
    m->mutable_normality()->set_a_squared_adjusted(c.normality.a_squared_adjusted);
    m->mutable_normality()->set_p_value(c.normality.p_value);
  }
  m->set_normality_rejected(c.normality_rejected);
  m->set_meaningful(c.meaningful);
  m->set_note(c.note);
}

}  // namespace rivet::api
