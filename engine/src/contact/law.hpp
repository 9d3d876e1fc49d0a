#pragma once
// One interaction class resolved into the constants its sub-models use, and the dispatch
// that picks the kernel instantiation for it once per force evaluation: a scene pays only
// for the sub-models it switches on (no per-pair branches on what is enabled).
#include <algorithm>

#include "contact/adhesion.hpp"
#include "contact/normal.hpp"
#include "contact/rolling.hpp"
#include "contact/tangential.hpp"
#include "recoat/contact_law.hpp"

namespace recoat::detail {

struct ResolvedLaw {
  NormalLaw normal;
  TangentialLaw tangential;
  RollingLaw rolling_law = RollingLaw::none;
  RollingParams rolling;
  AdhesionLaw adhesion;
  bool adhesion_kernel = false;  // run the adhesion code (active, or forced for benchmarks)

  ResolvedLaw() = default;
  explicit ResolvedLaw(const ContactLaw& c)
      : normal(c.normal), tangential(c.tangential, c.normal.stiffness), adhesion(c.adhesion) {
    rolling_law = c.rolling.law;
    rolling.eta = c.rolling.viscous_coefficient;
    rolling.mu = c.rolling.friction;
    rolling.k = c.rolling.stiffness_ratio * c.normal.stiffness;
    rolling.inv_k = rolling.k > 0.0 ? 1.0 / rolling.k : 0.0;
    rolling.always_increment = tangential.always_increment;
    if (rolling_law == RollingLaw::viscous && rolling.eta <= 0.0) rolling_law = RollingLaw::none;
    if (rolling_law == RollingLaw::spring && rolling.mu <= 0.0) rolling_law = RollingLaw::none;
    adhesion_kernel = adhesion.active();
  }
  // Distance beyond contact at which the law still acts (the adhesion cut-off g*).
  double reach() const { return adhesion.active() ? adhesion.reach() : 0.0; }
  bool needs_tangential_history() const { return tangential.active(); }
  bool needs_rolling_history() const { return rolling_law == RollingLaw::spring; }
};

// Calls f.template operator()<Tangential, Rolling, Adhesion>() for the law's combination.
template <class F>
void dispatch(const ResolvedLaw& law, F&& f) {
  auto with_adhesion = [&]<bool T, RollingLaw R>() {
    if (law.adhesion_kernel)
      f.template operator()<T, R, true>();
    else
      f.template operator()<T, R, false>();
  };
  auto with_rolling = [&]<bool T>() {
    switch (law.rolling_law) {
      case RollingLaw::none: with_adhesion.template operator()<T, RollingLaw::none>(); break;
      case RollingLaw::viscous: with_adhesion.template operator()<T, RollingLaw::viscous>(); break;
      case RollingLaw::spring: with_adhesion.template operator()<T, RollingLaw::spring>(); break;
    }
  };
  if (law.tangential.active())
    with_rolling.template operator()<true>();
  else
    with_rolling.template operator()<false>();
}

}  // namespace recoat::detail
