#pragma once
// Parameters of one interaction class (particle-particle, particle-substrate, particle-blade, ...),
// composed of four switchable sub-models as in docs/model.md sections 3-6. All values in SI units.
// A sub-model whose coefficient is zero is switched off and its code is compiled out of the
// force kernel that the scene runs (see src/contact/law_dispatch.hpp).

namespace recoat {

// [3] Linear spring-dashpot. Damping follows from the coefficient of restitution of the
// full damped half-period: d_N = 2|ln e| sqrt(k_N m_eff) / sqrt(ln^2 e + pi^2).
struct NormalModel {
  double stiffness = 0.05;     // k_N [N/m]
  double restitution = 0.4;    // e [-], in [0, 1]
  bool tension_cutoff = true;  // drop tensile dashpot force at the end of a collision (4C default)
};

// [4] Which rule advances the tangential spring after a slip step (docs/model.md Q10).
enum class SlipHistory {
  skip_after_slip,  // 4C: the step after a slip adds no dt*v_t increment (default)
  always_increment  // Cundall-Strack: the increment is added every step
};

// [4] Linear spring with history, Coulomb limit on the contact normal force.
struct TangentialModel {
  double friction = 0.4;  // mu [-]; 0 switches tangential contact off
  // k_T / k_N = 2(1-nu)/(2-nu); 0.7937 for nu = 0.342 (Ti-6Al-4V, docs/model.md 14.2).
  double stiffness_ratio = 0.7937;
  SlipHistory slip_history = SlipHistory::skip_after_slip;
};

enum class RollingLaw {
  none,
  viscous,  // [5a]/[14.1]: M_i = -eta_R |F_N| R_eff (w_i - w_j)_perp, no history
  spring    // [5b]: elastic-plastic spring with history, capped at mu_R |F_N|
};

struct RollingModel {
  RollingLaw law = RollingLaw::none;
  double viscous_coefficient = 0.0;  // eta_R [s], viscous law only
  double friction = 0.0;             // mu_R [-], spring law only (torque cap mu_R |F_N| R_r)
  double stiffness_ratio = 0.7937;   // k_R / k_N, spring law only
};

// [6.1] van der Waals / DMT adhesion acting at a distance: F = 4 pi gamma R_eff up to the gap
// g0 = sqrt(A / (24 pi gamma)), then A R_eff / (6 g^2) up to g* = g0 / sqrt(c_FPO), then 0.
struct AdhesionModel {
  double surface_energy = 0.0;         // gamma [J/m^2]; 0 switches adhesion off
  double hamaker = 40e-20;             // A [J]
  double cutoff_force_fraction = 0.01; // c_FPO [-], in (0, 1)
};

struct ContactLaw {
  NormalModel normal;
  TangentialModel tangential;
  RollingModel rolling;
  AdhesionModel adhesion;
};

}  // namespace recoat
