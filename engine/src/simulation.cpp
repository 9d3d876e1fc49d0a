#include "recoat/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>

#include "simulation_impl.hpp"
#include "validation.hpp"
#include "walls/wall_geometry.hpp"

namespace recoat {
using detail::Index;

namespace {
std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}
}  // namespace

Simulation::Impl::Impl(Scene s, SimulationOptions o) : scene(std::move(s)), opt(o) {
  if (auto errors = validate(scene, opt); !errors.empty()) throw InvalidScene(std::move(errors));
  for (auto& w : scene.walls)
    if (auto* pl = std::get_if<Plane>(&w.shape)) pl->normal.normalize();

  box = detail::PeriodicBox(scene.domain);
  threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  field.box = &box;
  field.threads = threads;
  field.pair_law = detail::ResolvedLaw(scene.interactions[0]);
  for (const auto& w : scene.walls) field.wall_laws.emplace_back(scene.interactions[w.interaction]);
  if (!opt.skip_inactive_adhesion) {
    field.pair_law.adhesion_kernel = true;
    for (auto& l : field.wall_laws) l.adhesion_kernel = true;
  }
  if (opt.force_path == ForcePath::reference)
    reference = std::make_unique<detail::ReferenceForces>(box, field.pair_law, field.wall_laws);

  const std::size_t n = scene.particles.size();
  p.x.resize(n); p.v.resize(n); p.w.resize(n);
  p.f.assign(n, Vec3::Zero()); p.t.assign(n, Vec3::Zero()); p.x_build.resize(n);
  p.radius.resize(n); p.inv_radius.resize(n); p.mass.resize(n); p.inv_mass.resize(n);
  p.inv_inertia.resize(n); p.material.resize(n); p.id.resize(n); p.fixed.resize(n);
  p.asleep.assign(n, 0); p.calm.assign(n, 0);
  double r_min = INFINITY, r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Particle& q = scene.particles[i];
    const double r = q.radius;
    p.x[i] = q.position; p.v[i] = q.velocity; p.w[i] = q.angular_velocity;
    p.radius[i] = r;
    p.inv_radius[i] = 1.0 / r;
    p.mass[i] = 4.0 / 3.0 * std::numbers::pi * r * r * r * scene.materials[q.material].density;
    p.inv_mass[i] = 1.0 / p.mass[i];
    p.inv_inertia[i] = 1.0 / (0.4 * p.mass[i] * r * r);
    p.material[i] = q.material;
    p.id[i] = q.id;
    p.fixed[i] = q.fixed ? 1 : 0;
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
  }
  dt_crit = detail::critical_time_step(scene);
  dt = planned_time_step(scene, opt);
  skin = detail::effective_skin(scene, opt);
  pair_extra = field.pair_law.reach() + skin;
  wake_distance = opt.sleep.wake_distance > 0 ? opt.sleep.wake_distance : 2.0 * r_max + skin;
  for (const auto& w : scene.walls) walls.push_back({w, Vec3::Zero(), 0.0});
  wall_lists.resize(walls.size());
  grid.setup(box, 2.0 * r_max + pair_extra);

  rebuild();
  evaluate_forces();
  wall_power = driven_power();
  const Diagnostics d0 = Simulation::Impl::diagnostics_now();
  energy0 = d0.total_energy;
  budget0 = energy0 - gravity_potential_min();
  if (opt.diagnostics_interval) {
    log.push_back(d0);
    log.back().dissipated_work = 0.0;  // by definition at t = 0
  }
}

void Simulation::Impl::rebuild() {
  const std::size_t n_old = p.size();
  std::vector<Index> kept;
  kept.reserve(n_old);
  std::size_t next_leaving = 0;
  std::sort(leaving.begin(), leaving.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; i < n_old; ++i) {
    const bool left = next_leaving < leaving.size() && leaving[next_leaving].first == i;
    if (left || box.outside(p.x[i])) {
      // Where and when it left; its energy as it is now, the part the balance still counts.
      removed.push_back(left ? leaving[next_leaving++].second : RemovedParticle{p.id[i], p.x[i], p.v[i], p.radius[i], time});
      if (!p.fixed[i])
        removed_energy += 0.5 * p.mass[i] * p.v[i].squaredNorm() + 0.5 * p.w[i].squaredNorm() / p.inv_inertia[i] -
                          p.mass[i] * scene.gravity.dot(p.x[i]);
    } else {
      kept.push_back(static_cast<Index>(i));
    }
  }
  leaving.clear();
  outside_seen = 0;
  Vec3 lo = box.hi, hi = box.lo;
  for (Index i : kept) {
    box.wrap(p.x[i]);
    lo = lo.cwiseMin(p.x[i]);
    hi = hi.cwiseMax(p.x[i]);
  }
  if (!kept.empty()) grid.choose_axes(lo, hi);
  std::vector<Index> order = kept;
  if (opt.sort_particles) {
    grid.bin(p.x, kept);
    order = grid.order();
  }
  bool identity = order.size() == n_old;
  for (std::size_t k = 0; identity && k < order.size(); ++k) identity = order[k] == k;

  // The last list becomes the spare (its history is carried over below); the spare's buffers
  // take the new one, so a rebuild allocates nothing once sizes have settled.
  std::swap(pairs, spare_pairs);
  const detail::PairList& old_pairs = spare_pairs;
  std::vector<detail::WallList> old_walls = std::move(wall_lists);
  if (!identity) p.permute(order, threads);
  const std::size_t n = p.size();

  if (opt.neighbor_search == NeighborSearch::cell_grid) {
    std::vector<Index> all(n);
    std::iota(all.begin(), all.end(), Index{0});
    grid.bin(p.x, all);
    grid.build_pairs(p, box, pair_extra, threads, pairs);
  } else {
    detail::build_pairs_brute_force(p, box, pair_extra, pairs);
  }
  pairs.sqrt_m_eff.resize(pairs.size());
  pairs.r_eff.resize(pairs.size());
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    for (Index k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
      const Index j = pairs.j[k];
      pairs.sqrt_m_eff[k] = std::sqrt(p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]));
      pairs.r_eff[k] = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
    }
  pairs.history.resize_layout(pairs.size(), field.pair_law.needs_tangential_history(),
                              field.pair_law.needs_rolling_history());
  detail::transfer_history(old_pairs, order, threads, pairs);

  wall_lists.assign(walls.size(), {});
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const auto& law = field.wall_laws[w];
    const double reach = law.reach() + skin;
    auto& list = wall_lists[w];
    std::vector<std::uint8_t> near(n);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t i = 0; i < n; ++i)
      near[i] = detail::closest_point(walls[w].wall.shape, p.x[i]).dist - p.radius[i] < reach;
    for (std::size_t i = 0; i < n; ++i)
      if (near[i]) list.particle.push_back(static_cast<Index>(i));
    list.history.reset_layout(list.size(), law.needs_tangential_history(), law.needs_rolling_history());
    if (w < old_walls.size()) detail::transfer_history(old_walls[w], order, n_old, list);
    walls[w].travel_since_build = 0.0;
  }
  fixed_particles.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (p.fixed[i]) fixed_particles.push_back(static_cast<Index>(i));
  field.prepare(pairs, wall_lists, n, opt.sleep.enabled ? &p.asleep : nullptr);
  asleep_at_prepare = asleep_count;
  p.x_build = p.x;
  need_rebuild = false;
  ++rebuilds;
}

void Simulation::Impl::evaluate_forces() {
  tally = reference ? reference->compute(p, walls, dt) : field.compute(p, pairs, wall_lists, walls, dt);
  if (tally.max_rel_overlap > peak_overlap) note_overlap_peak();
  peak_overlap = std::max(peak_overlap, tally.max_rel_overlap);
  if (tally.max_rel_overlap > opt.max_relative_overlap) {
    Diagnosis d;
    d.check = "overlap";
    d.particle_ids.push_back(p.id[tally.worst_i]);
    if (!tally.worst_is_wall) d.particle_ids.push_back(p.id[tally.worst_j]);
    d.message = "relative overlap " + fmt(tally.max_rel_overlap) + " exceeds the limit " +
                fmt(opt.max_relative_overlap) + (tally.worst_is_wall ? " (particle-wall)" : " (particle-particle)");
    // Where, and against what: a squeeze under a driven wall reads differently from a collision.
    const Index i = tally.worst_i;
    d.message += ": particle " + std::to_string(p.id[i]) + " (radius " + fmt(p.radius[i]) + " m) at (" + fmt(p.x[i][0]) +
                 ", " + fmt(p.x[i][1]) + ", " + fmt(p.x[i][2]) + ") m";
    // A driven wall presses on regardless of the force: a particle caught between it and another
    // wall or jammed powder is squeezed, which no time step cures. The deepest contact of a
    // squeeze may be the static side or another particle, so every wall either body touches is asked.
    auto touches = [&](Index k, const detail::WallState& w) {
      return detail::closest_point(w.wall.shape, p.x[k]).dist < p.radius[k];
    };
    std::string driven;
    for (const auto& w : walls)
      if (w.wall.velocity.squaredNorm() > 0 && (touches(i, w) || (!tally.worst_is_wall && touches(tally.worst_j, w))))
        driven = w.wall.name;
    if (tally.worst_is_wall) {
      const std::int32_t deepest = deepest_wall(i);
      const std::string name = deepest >= 0 ? walls[static_cast<std::size_t>(deepest)].wall.name : "?";
      d.message += " against the wall '" + name + "'";
      if (!driven.empty() && driven != name) d.message += ", pressed by '" + driven + "'";
    } else {
      d.message += " and particle " + std::to_string(p.id[tally.worst_j]);
      if (!driven.empty()) d.message += ", against the driven wall '" + driven + "'";
    }
    if (!driven.empty())
      d.hint = "the wall '" + driven + "' is driven: a particle caught between it and another wall or jammed powder " +
               "(a gap narrower than its diameter) is squeezed, not unstable; if that is expected, raise " +
               "numerics.max_relative_overlap (a spec allows up to 10), otherwise widen the gap or slow the wall";
    fail(std::move(d));
  }
}

// The wall particle i overlaps most deeply, or -1.
std::int32_t Simulation::Impl::deepest_wall(detail::Index i) const {
  double deepest = 0.0;
  std::int32_t found = -1;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const double g = detail::closest_point(walls[w].wall.shape, p.x[i]).dist - p.radius[i];
    if (g < deepest) deepest = g, found = static_cast<std::int32_t>(w);
  }
  return found;
}

// Rare after the first steps (the peak only grows), so the wall is found here, not in the kernels.
void Simulation::Impl::note_overlap_peak() {
  OverlapPeak& pk = overlap_peak;
  const Index i = tally.worst_i;
  pk.relative = tally.max_rel_overlap, pk.time = time, pk.step = steps;
  pk.particle_id = p.id[i];
  pk.partner_id = tally.worst_is_wall ? -1 : static_cast<std::int64_t>(p.id[tally.worst_j]);
  pk.wall = -1;
  if (tally.worst_is_wall) pk.wall = deepest_wall(i);
  for (int k = 0; k < 3; ++k) pk.position[k] = p.x[i][k];
}

double Simulation::Impl::driven_power() const {
  double power = 0.0;
  for (const auto& w : walls) power -= w.force.dot(w.wall.velocity);
  for (Index i : fixed_particles) power -= p.f[i].dot(p.v[i]);  // every step: not a pass over all
  return power;
}

double Simulation::Impl::gravity_potential() const {
  double u = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) u -= p.mass[i] * scene.gravity.dot(p.x[i]);
  return u;
}

double Simulation::Impl::gravity_potential_min() const {
  // -m g.x is smallest at the domain corner furthest along g.
  Vec3 corner;
  for (int a = 0; a < 3; ++a) corner[a] = scene.gravity[a] > 0 ? box.hi[a] : box.lo[a];
  double m = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) m += p.mass[i];
  return -m * scene.gravity.dot(corner);
}

void Simulation::Impl::fail(Diagnosis d) {
  broken = true;
  d.step = steps;
  d.time = time;
  if (d.hint.empty())
    d.hint = "time step " + fmt(dt) + " s against the bound 0.2*sqrt(m_min/k_N) (shortened for strong damping) = " + fmt(dt_crit) +
             " s; reduce time_step, or check the initial configuration and the wall speeds";
  throw UnstableRun(std::move(d));
}

void Simulation::Impl::advance() {
  const double h = 0.5 * dt;
  // The closing half kick of the last step, if deferred, is merged into this step's opening
  // one: one pass over the particles instead of two (same velocity Verlet, other rounding).
  const double kick = kick_pending ? dt : h;
  kick_pending = false;
  const Vec3 g = scene.gravity;
  const std::size_t n = p.size();
  double disp2 = 0.0;
  bool bad = false;
  std::size_t outside = 0;
  const double t_start = omp_get_wtime();
  {
    Vec3* __restrict x = p.x.data();
    Vec3* __restrict v = p.v.data();
    Vec3* __restrict w = p.w.data();
    Vec3* __restrict f = p.f.data();
    Vec3* __restrict t = p.t.data();
    const Vec3* __restrict xb = p.x_build.data();
    const double* __restrict inv_m = p.inv_mass.data();
    const double* __restrict inv_i = p.inv_inertia.data();
    const std::uint8_t* __restrict fixed = p.fixed.data();
    const std::uint8_t* __restrict asleep = p.asleep.data();
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : disp2) reduction(|| : bad) reduction(+ : outside)
    for (std::size_t i = 0; i < n; ++i) {
      if (!fixed[i] && !asleep[i]) {
        v[i] += kick * (f[i] * inv_m[i] + g);
        w[i] += (kick * inv_i[i]) * t[i];
      }
      f[i].setZero();  // used up; the force evaluation accumulates into zeroed arrays
      t[i].setZero();
      x[i] += dt * v[i];
      bad = bad || !std::isfinite(x[i].sum() + w[i].sum());
      // A particle on its way out does not move the lists' validity: the others never meet it.
      if (box.outside(x[i])) ++outside;
      else disp2 = std::max(disp2, (x[i] - xb[i]).squaredNorm());
    }
  }
  double wall_travel = 0.0;
  for (auto& w : walls) {
    detail::translate(w.wall.shape, dt * w.wall.velocity);
    w.travel_since_build += dt * w.wall.velocity.norm();
    wall_travel = std::max(wall_travel, w.travel_since_build);
  }
  time += dt;
  ++steps;
  if (bad) {
    Diagnosis d;
    d.check = "non_finite";
    for (std::size_t i = 0; i < n && d.particle_ids.size() < 10; ++i)
      if (!std::isfinite(p.x[i].sum() + p.w[i].sum())) d.particle_ids.push_back(p.id[i]);
    d.message = "non-finite position or velocity of " + std::to_string(d.particle_ids.size()) + "+ particle(s)";
    fail(std::move(d));
  }
  const double disp = std::sqrt(disp2);
  const double t_drift = omp_get_wtime();
  if (outside > outside_seen) note_leaving();
  const bool removal_due = !leaving.empty() && steps - leaving_since >= kRemovalDelay;
  if (need_rebuild || removal_due || 2.0 * disp > skin || disp + wall_travel > skin) rebuild();
  const double t_build = omp_get_wtime();
  evaluate_forces();
  const double t_forces = omp_get_wtime();
  const bool check_sleep = opt.sleep.enabled && steps % opt.sleep.check_interval == 0;
  const bool check_energy = steps % opt.energy_check_interval == 0;
  const bool record = opt.diagnostics_interval && steps % opt.diagnostics_interval == 0;
  // Velocities are looked at only by the checks below and between run() calls.
  if (check_sleep || check_energy || record) close_kick();
  else kick_pending = true;
  const double t_kick = omp_get_wtime();
  phase.integrate += (t_drift - t_start) + (t_kick - t_forces);
  phase.neighbor_build += t_build - t_drift;
  phase.forces += t_forces - t_build;
  const double power = driven_power();
  wall_work += 0.5 * (wall_power + power) * dt;
  wall_power = power;
  if (check_sleep) update_sleep();
  if (check_energy) check_kinetic_energy();
  if (record) log.push_back(diagnostics_now());
  phase.checks += omp_get_wtime() - t_kick;
}

void Simulation::Impl::note_leaving() {
  std::size_t count = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!box.outside(p.x[i])) continue;
    ++count;
    const auto i_ = static_cast<detail::Index>(i);
    if (std::none_of(leaving.begin(), leaving.end(), [&](const auto& l) { return l.first == i_; })) {
      if (leaving.empty()) leaving_since = steps;
      leaving.push_back({i_, RemovedParticle{p.id[i], p.x[i], p.v[i], p.radius[i], time}});
    }
  }
  outside_seen = count;
}

void Simulation::Impl::synchronize() {
  if (!kick_pending) return;
  kick_pending = false;
  close_kick();
}

void Simulation::Impl::close_kick() {
  const double h = 0.5 * dt;
  const Vec3 g = scene.gravity;
  const std::size_t n = p.size();
  bool bad = false;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(|| : bad)
  for (std::size_t i = 0; i < n; ++i) {
    if (p.fixed[i] || p.asleep[i]) continue;
    p.v[i] += h * (p.f[i] * p.inv_mass[i] + g);
    p.w[i] += (h * p.inv_inertia[i]) * p.t[i];
    bad = bad || !std::isfinite(p.v[i].sum() + p.w[i].sum());
  }
  if (bad) {
    Diagnosis d;
    d.check = "non_finite";
    for (std::size_t i = 0; i < n && d.particle_ids.size() < 10; ++i)
      if (!std::isfinite(p.v[i].sum() + p.w[i].sum())) d.particle_ids.push_back(p.id[i]);
    d.message = "non-finite velocity or force on " + std::to_string(d.particle_ids.size()) + "+ particle(s)";
    fail(std::move(d));
  }
}

void Simulation::Impl::update_sleep() {
  const std::size_t n = p.size();
  const SleepOptions& o = opt.sleep;
  const double vs2 = o.speed * o.speed, as2 = o.acceleration * o.acceleration;
  const auto needed = static_cast<std::uint16_t>(
      std::clamp(std::ceil(o.window / (double(o.check_interval) * dt)), 1.0, 65000.0));
  const Vec3 g = scene.gravity;
  std::vector<const detail::WallState*> moving_walls;
  for (const auto& w : walls)
    if (w.wall.velocity.squaredNorm() > 0) moving_walls.push_back(&w);
  moving.resize(n);
  std::size_t count = 0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : count)
  for (std::size_t i = 0; i < n; ++i) {
    bool near_wall = false;
    for (const auto* w : moving_walls)
      near_wall = near_wall || detail::closest_point(w->wall.shape, p.x[i]).dist - p.radius[i] < wake_distance;
    if (p.fixed[i]) {  // prescribed motion: never sleeps, wakes sleepers when it moves
      moving[i] = p.v[i].squaredNorm() > 0 || p.w[i].squaredNorm() > 0;
      continue;
    }
    if (p.asleep[i]) {
      moving[i] = 0;
      if (near_wall) p.asleep[i] = 0, p.calm[i] = 0;
      else ++count;
      continue;
    }
    const double v2 = p.v[i].squaredNorm(), w2 = p.w[i].squaredNorm() * p.radius[i] * p.radius[i];
    const double a2 = (p.f[i] * p.inv_mass[i] + g).squaredNorm();
    moving[i] = v2 > 4 * vs2 || w2 > 4 * vs2 || a2 > 4 * as2;
    const bool calm = v2 < vs2 && w2 < vs2 && a2 < as2 && !near_wall;
    p.calm[i] = calm ? static_cast<std::uint16_t>(std::min<int>(p.calm[i] + 1, 65000)) : 0;
    if (p.calm[i] >= needed) {
      p.asleep[i] = 1;
      p.v[i].setZero();
      p.w[i].setZero();
      ++count;
    }
  }
  // A sleeper wakes when an awake partner within the pair list's reach is moving. Serial: a
  // woken particle is not `moving`, so this cannot cascade within one check.
  if (count > 0) {
    for (std::size_t i = 0; i < n; ++i)
      for (Index k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
        const Index j = pairs.j[k];
        if (p.asleep[i] == p.asleep[j]) continue;
        const Index s = p.asleep[i] ? static_cast<Index>(i) : j, a = p.asleep[i] ? j : static_cast<Index>(i);
        if (!moving[a]) continue;
        Vec3 d = p.x[j] - p.x[i];
        if (pairs.image[k] != detail::PeriodicBox::kNoShift) d += box.shift[pairs.image[k]];
        const double reach = p.radius[i] + p.radius[j] + pair_extra;
        if (d.squaredNorm() < reach * reach) {
          p.asleep[s] = 0;
          p.calm[s] = 0;
          --count;
        }
      }
  }
  asleep_count = count;
  // Re-balance the threads' work when the sleeping set has changed by more than 5 %.
  if (threads > 1 && (asleep_count > asleep_at_prepare ? asleep_count - asleep_at_prepare
                                                       : asleep_at_prepare - asleep_count) > n / 20) {
    field.prepare(pairs, wall_lists, n, &p.asleep);
    asleep_at_prepare = asleep_count;
  }
}

void Simulation::Impl::wake_all() {
  std::fill(p.asleep.begin(), p.asleep.end(), 0);
  std::fill(p.calm.begin(), p.calm.end(), 0);
  asleep_count = 0;
}

void Simulation::Impl::check_kinetic_energy() {
  double ke = 0.0, vmax2 = 0.0;
  std::size_t fastest = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    ke += 0.5 * p.mass[i] * p.v[i].squaredNorm() + 0.5 * p.w[i].squaredNorm() / p.inv_inertia[i];
    if (p.v[i].squaredNorm() > vmax2) { vmax2 = p.v[i].squaredNorm(); fastest = i; }
  }
  double adhesive = 0.0;
  bool any_adhesion = field.pair_law.adhesion.active();
  for (const auto& l : field.wall_laws) any_adhesion = any_adhesion || l.adhesion.active();
  if (any_adhesion) adhesive = field.energy(p, pairs, wall_lists, walls).u_adhesive;
  // Largest kinetic energy a dissipative system could have reached (E_el >= 0 dropped).
  const double budget = budget0 + wall_work - adhesive - removed_energy;
  if (ke > opt.kinetic_energy_factor * std::max(budget, 0.0) + 1e-300) {
    Diagnosis d;
    d.check = "kinetic_energy";
    if (p.size()) d.particle_ids.push_back(p.id[fastest]);
    d.message = "kinetic energy " + fmt(ke) + " J exceeds " + fmt(opt.kinetic_energy_factor) +
                " x the energy available " + fmt(budget) + " J (fastest particle at " + fmt(std::sqrt(vmax2)) +
                " m/s): energy is being created";
    fail(std::move(d));
  }
}

Diagnostics Simulation::Impl::diagnostics_now() const {
  Diagnostics d;
  d.step = steps;
  d.time = time;
  d.particles = p.size();
  d.removed = removed.size();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double s2 = p.v[i].squaredNorm();
    d.max_speed = std::max(d.max_speed, std::sqrt(s2));
    if (std::sqrt(s2) < opt.rest_speed) ++d.at_rest;
    d.asleep += p.asleep[i];
    if (p.fixed[i]) continue;
    d.kinetic_translational += 0.5 * p.mass[i] * s2;
    d.kinetic_rotational += 0.5 * p.w[i].squaredNorm() / p.inv_inertia[i];
  }
  d.potential_gravity = gravity_potential();
  const detail::ForceTally e = field.energy(p, pairs, wall_lists, walls);
  d.potential_elastic = e.u_elastic;
  d.potential_adhesive = e.u_adhesive;
  d.contacts_particle = e.contacts_pp;
  d.contacts_wall = e.contacts_pw;
  d.max_relative_overlap = e.max_rel_overlap;
  d.peak_relative_overlap = peak_overlap;
  d.coordination_number = p.size() ? double(2 * e.contacts_pp + e.contacts_pw) / double(p.size()) : 0.0;
  d.wall_work = wall_work;
  d.total_energy =
      d.kinetic_translational + d.kinetic_rotational + d.potential_elastic + d.potential_adhesive + d.potential_gravity;
  d.dissipated_work = energy0 + wall_work - d.total_energy - removed_energy;
  d.neighbor_rebuilds = rebuilds;
  return d;
}

// --- public interface -------------------------------------------------------------------

Simulation::Simulation(Scene scene, SimulationOptions options)
    : impl_(std::make_unique<Impl>(std::move(scene), options)) {}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::run(std::uint64_t steps, const ProgressCallback& callback, std::uint64_t callback_interval) {
  if (impl_->broken) throw std::logic_error("simulation stopped by a stability guard cannot continue");
  if (callback_interval == 0) callback_interval = 1;
  for (std::uint64_t s = 1; s <= steps; ++s) {
    impl_->advance();
    if (callback && (s % callback_interval == 0 || s == steps)) {
      impl_->synchronize();
      if (!callback(Progress{s, steps, impl_->time})) throw Cancelled();
    }
  }
  impl_->synchronize();  // between run() calls velocities are at whole steps
  if (!impl_->leaving.empty()) impl_->rebuild();  // and every particle that left is gone
}

double Simulation::time() const { return impl_->time; }
double planned_time_step(const Scene& scene, const SimulationOptions& opt) {
  return opt.time_step > 0.0 ? opt.time_step : detail::critical_time_step(scene) * (opt.time_step_factor / 0.2);
}

double Simulation::time_step() const { return impl_->dt; }
double Simulation::critical_time_step() const { return impl_->dt_crit; }
std::uint64_t Simulation::steps_done() const { return impl_->steps; }
std::size_t Simulation::particle_count() const { return impl_->p.size(); }
int Simulation::threads() const { return impl_->threads; }
Diagnostics Simulation::diagnostics() const { return impl_->diagnostics_now(); }
OverlapPeak Simulation::overlap_peak() const { return impl_->overlap_peak; }
PhaseTimes Simulation::phase_times() const { return impl_->phase; }
const std::vector<Diagnostics>& Simulation::diagnostics_log() const { return impl_->log; }
const std::vector<RemovedParticle>& Simulation::removed() const { return impl_->removed; }
std::size_t Simulation::wall_count() const { return impl_->walls.size(); }
Wall Simulation::wall(std::size_t i) const { return impl_->walls.at(i).wall; }
Vec3 Simulation::wall_force(std::size_t i) const { return impl_->walls.at(i).force; }
const Scene& Simulation::scene() const { return impl_->scene; }
const SimulationOptions& Simulation::options() const { return impl_->opt; }

void Simulation::set_wall_velocity(std::size_t i, const Vec3& velocity) {
  if (!velocity.allFinite()) throw std::invalid_argument("set_wall_velocity: velocity must be finite");
  impl_->walls.at(i).wall.velocity = velocity;
  impl_->wall_power = impl_->driven_power();
}

void Simulation::set_gravity(const Vec3& gravity) {
  for (int a = 0; a < 3; ++a)
    if (impl_->box.periodic[a] && gravity[a] != 0.0)
      throw std::invalid_argument("set_gravity: gravity must have no component along a periodic direction");
  if (!gravity.allFinite()) throw std::invalid_argument("set_gravity: gravity must be finite");
  // Keep the energy balance continuous: re-base E(0) on the new potential.
  const double before = impl_->gravity_potential(), before_min = impl_->gravity_potential_min();
  impl_->scene.gravity = gravity;
  impl_->wake_all();
  impl_->energy0 += impl_->gravity_potential() - before;
  impl_->budget0 += (impl_->gravity_potential() - before) - (impl_->gravity_potential_min() - before_min);
}

ParticleSnapshot Simulation::snapshot() const {
  const auto& p = impl_->p;
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  ParticleSnapshot s;
  for (std::size_t i : order) {
    s.id.push_back(p.id[i]);
    Vec3 x = p.x[i];
    impl_->box.wrap(x);  // storage is wrapped only on rebuild
    s.position.push_back(x);
    s.velocity.push_back(p.v[i]);
    s.angular_velocity.push_back(p.w[i]);
    s.force.push_back(p.f[i]);
    s.torque.push_back(p.t[i]);
    s.radius.push_back(p.radius[i]);
    s.material.push_back(p.material[i]);
  }
  return s;
}

std::size_t ParticleSnapshot::index_of(std::uint64_t stable_id) const {
  auto it = std::lower_bound(id.begin(), id.end(), stable_id);
  if (it == id.end() || *it != stable_id) throw std::out_of_range("no particle with id " + std::to_string(stable_id));
  return static_cast<std::size_t>(it - id.begin());
}

std::vector<std::pair<std::uint64_t, std::uint64_t>> Simulation::neighbor_pairs() const {
  const auto& p = impl_->p;
  const auto& l = impl_->pairs;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> out;
  out.reserve(l.size());
  for (std::size_t i = 0; i + 1 < l.start.size(); ++i)
    for (Index k = l.start[i]; k < l.start[i + 1]; ++k) {
      const auto a = p.id[i], b = p.id[l.j[k]];
      out.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace recoat
