// Simulation::save_state / restore_state: everything a step reads that the scene and options do
// not fix, in storage order, so that a restored simulation takes the very steps (bit for bit) the
// saved one would have taken. Derived constants (time step, laws, grid geometry) are rebuilt by
// the constructor from the same scene and options and only checked here.
#include <bit>

#include "simulation_impl.hpp"
#include "state_io.hpp"

namespace recoat {
namespace {

constexpr std::uint64_t kMagic = 0x31'74'61'74'73'63'65'72;  // "recstat1"

void put_history(detail::StateWriter& w, const detail::ContactHistory& h) {
  w.put(h.xi_t), w.put(h.xi_r), w.put(h.stick_t), w.put(h.stick_r), w.put(h.touching);
  w.put(h.tangential), w.put(h.rolling);
}

void get_history(detail::StateReader& r, detail::ContactHistory& h, std::size_t n) {
  r.get(h.xi_t), r.get(h.xi_r), r.get(h.stick_t), r.get(h.stick_r), r.get(h.touching);
  r.get(h.tangential), r.get(h.rolling);
  if (h.touching.size() != n || h.xi_t.size() != (h.tangential ? n : 0) || h.stick_t.size() != h.xi_t.size() ||
      h.xi_r.size() != (h.rolling ? n : 0) || h.stick_r.size() != h.xi_r.size())
    detail::StateReader::fail("contact history sizes");
}

// What must agree between the saved simulation and the one restoring it.
struct Fingerprint {
  std::uint64_t scene_particles, walls, dt_bits, threads, materials;
  bool operator==(const Fingerprint&) const = default;
};

Fingerprint fingerprint(const Simulation::Impl& s) {
  return {s.scene.particles.size(), s.scene.walls.size(), std::bit_cast<std::uint64_t>(s.dt),
          static_cast<std::uint64_t>(s.threads), s.scene.materials.size()};
}

}  // namespace

std::string Simulation::save_state() const {
  const Impl& s = *impl_;
  if (s.broken) throw std::logic_error("save_state: a simulation stopped by a stability guard has no state to keep");
  if (s.reference) throw std::logic_error("save_state: the reference force path keeps no checkpoints");
  detail::StateWriter w;
  w.put(kMagic);
  w.put(fingerprint(s));
  w.put(s.scene.gravity);
  const auto& p = s.p;
  w.put(p.x), w.put(p.v), w.put(p.w), w.put(p.f), w.put(p.t), w.put(p.x_build);
  w.put(p.radius), w.put(p.inv_radius), w.put(p.mass), w.put(p.inv_mass), w.put(p.inv_inertia);
  w.put(p.material), w.put(p.id), w.put(p.fixed), w.put(p.asleep), w.put(p.calm);
  w.put(s.pairs.start), w.put(s.pairs.j), w.put(s.pairs.image), w.put(s.pairs.sqrt_m_eff), w.put(s.pairs.r_eff);
  put_history(w, s.pairs.history);
  w.put<std::uint64_t>(s.walls.size());
  for (const auto& ws : s.walls) w.put(ws.wall), w.put(ws.force), w.put(ws.travel_since_build);
  for (const auto& l : s.wall_lists) w.put(l.particle), put_history(w, l.history);
  w.put(s.grid.slow_axis()), w.put(s.grid.axes_chosen());
  // The threads' split of the work as the last prepare() left it (it is re-done only when the
  // sleeping set changes enough, so it is history too).
  w.put(s.field.first), w.put(s.field.spill_end), w.put(s.field.low_begin);
  std::vector<std::uint64_t> low_sizes;
  for (const auto& b : s.field.f_low) low_sizes.push_back(b.size());
  w.put(low_sizes);
  w.put(s.time), w.put(s.steps), w.put(s.rebuilds), w.put(s.need_rebuild);
  w.put_each(s.removed);
  w.put<std::uint64_t>(s.leaving.size());
  for (const auto& [i, r] : s.leaving) w.put(i), w.put(r);
  w.put<std::uint64_t>(s.outside_seen), w.put(s.leaving_since);
  w.put(s.log), w.put(s.tally), w.put(s.peak_overlap), w.put(s.overlap_peak);
  w.put(s.energy0), w.put(s.wall_work), w.put(s.wall_power), w.put(s.budget0), w.put(s.removed_energy);
  w.put(s.fixed_particles), w.put<std::uint64_t>(s.asleep_count), w.put<std::uint64_t>(s.asleep_at_prepare);
  w.put(s.phase);
  return w.take();
}

void Simulation::restore_state(std::string_view bytes) {
  Impl& s = *impl_;
  using detail::StateReader;
  StateReader r(bytes);
  if (r.get<std::uint64_t>() != kMagic) StateReader::fail("not a simulation state");
  if (!(r.get<Fingerprint>() == fingerprint(s)))
    throw std::invalid_argument(
        "checkpoint of another simulation (particle count, walls, materials, time step or thread count differ)");
  // Everything is read into temporaries and checked first: damaged bytes leave this simulation
  // as it was.
  Vec3 gravity;
  r.get(gravity);
  detail::ParticleStore p;
  r.get(p.x), r.get(p.v), r.get(p.w), r.get(p.f), r.get(p.t), r.get(p.x_build);
  r.get(p.radius), r.get(p.inv_radius), r.get(p.mass), r.get(p.inv_mass), r.get(p.inv_inertia);
  r.get(p.material), r.get(p.id), r.get(p.fixed), r.get(p.asleep), r.get(p.calm);
  const std::size_t n = p.x.size();
  for (std::size_t a : {p.v.size(), p.w.size(), p.f.size(), p.t.size(), p.x_build.size(), p.radius.size(),
                        p.inv_radius.size(), p.mass.size(), p.inv_mass.size(), p.inv_inertia.size(),
                        p.material.size(), p.id.size(), p.fixed.size(), p.asleep.size(), p.calm.size()})
    if (a != n) StateReader::fail("particle array sizes");
  if (n > s.scene.particles.size()) StateReader::fail("more particles than the scene has");
  for (int m : p.material)
    if (m < 0 || static_cast<std::size_t>(m) >= s.scene.materials.size()) StateReader::fail("particle material");
  detail::PairList pairs;
  r.get(pairs.start), r.get(pairs.j), r.get(pairs.image), r.get(pairs.sqrt_m_eff), r.get(pairs.r_eff);
  const std::size_t m = pairs.j.size();
  if (pairs.start.size() != n + 1 || pairs.start.back() != m || pairs.image.size() != m ||
      pairs.sqrt_m_eff.size() != m || pairs.r_eff.size() != m)
    StateReader::fail("pair list sizes");
  for (std::size_t i = 0; i < n; ++i)
    if (pairs.start[i] > pairs.start[i + 1]) StateReader::fail("pair list starts");
  for (auto j : pairs.j)
    if (j >= n) StateReader::fail("pair partner");
  get_history(r, pairs.history, m);
  if (r.get<std::uint64_t>() != s.walls.size()) StateReader::fail("wall count");
  std::vector<detail::WallState> walls = s.walls;
  for (auto& ws : walls) {
    const std::string name = ws.wall.name;
    const int interaction = ws.wall.interaction;
    r.get(ws.wall), r.get(ws.force), r.get(ws.travel_since_build);
    if (ws.wall.name != name || ws.wall.interaction != interaction) StateReader::fail("walls of another scene");
  }
  std::vector<detail::WallList> wall_lists(s.walls.size());
  for (auto& l : wall_lists) {
    r.get(l.particle);
    for (auto i : l.particle)
      if (i >= n) StateReader::fail("wall list particle");
    get_history(r, l.history, l.particle.size());
  }
  const int slow = r.get<int>();
  const bool chosen = r.get<bool>();
  if (slow < 0 || slow > 2) StateReader::fail("grid axes");
  std::vector<std::size_t> first, spill_end, low_begin;
  std::vector<std::uint64_t> low_sizes;
  r.get(first), r.get(spill_end), r.get(low_begin), r.get(low_sizes);
  const auto nt = static_cast<std::size_t>(s.threads);
  if (first.size() != nt + 1 || spill_end.size() != nt || low_begin.size() != nt || low_sizes.size() != nt)
    StateReader::fail("thread split");
  for (std::size_t k = 0; k < nt; ++k)
    if (first[k] > first[k + 1] || first[k + 1] > n || spill_end[k] < first[k + 1] || spill_end[k] > n ||
        low_begin[k] > n || low_sizes[k] > n - low_begin[k])
      StateReader::fail("thread split");
  double time;
  std::uint64_t steps, rebuilds;
  bool need_rebuild;
  r.get(time), r.get(steps), r.get(rebuilds), r.get(need_rebuild);
  std::vector<RemovedParticle> removed;
  r.get_each(removed);
  const auto leaving_count = r.get<std::uint64_t>();
  if (leaving_count > n) StateReader::fail("leaving count");
  std::vector<std::pair<detail::Index, RemovedParticle>> leaving(leaving_count);
  for (auto& [i, rp] : leaving) {
    r.get(i), r.get(rp);
    if (i >= n) StateReader::fail("leaving particle");
  }
  std::uint64_t outside_seen, leaving_since, asleep_count, asleep_at_prepare;
  r.get(outside_seen), r.get(leaving_since);
  std::vector<Diagnostics> log;
  detail::ForceTally tally;
  double peak_overlap, energy0, wall_work, wall_power, budget0, removed_energy;
  OverlapPeak overlap_peak;
  r.get(log), r.get(tally), r.get(peak_overlap), r.get(overlap_peak);
  if (overlap_peak.wall < -1 || overlap_peak.wall >= static_cast<std::int64_t>(walls.size())) StateReader::fail("overlap peak");
  r.get(energy0), r.get(wall_work), r.get(wall_power), r.get(budget0), r.get(removed_energy);
  std::vector<detail::Index> fixed_particles;
  r.get(fixed_particles), r.get(asleep_count), r.get(asleep_at_prepare);
  for (auto i : fixed_particles)
    if (i >= n) StateReader::fail("fixed particle");
  if (tally.worst_i >= std::max<std::size_t>(n, 1) || tally.worst_j >= std::max<std::size_t>(n, 1))
    StateReader::fail("force tally");
  PhaseTimes phase;
  r.get(phase);
  if (!r.done()) StateReader::fail("bytes after the end");

  // All read and checked: take it.
  s.scene.gravity = gravity;
  s.p = std::move(p);
  s.pairs = std::move(pairs);
  s.walls = std::move(walls);
  s.wall_lists = std::move(wall_lists);
  s.grid.set_axes(slow, chosen);
  auto& f = s.field;
  f.first = std::move(first), f.spill_end = std::move(spill_end), f.low_begin = std::move(low_begin);
  f.size_bands(nt);
  for (std::size_t k = 0; k < nt; ++k) f.size_bands_of(k, f.spill_end[k] - f.first[k + 1], low_sizes[k]);
  s.time = time, s.steps = steps, s.rebuilds = rebuilds, s.need_rebuild = need_rebuild;
  s.removed = std::move(removed);
  s.leaving = std::move(leaving);
  s.outside_seen = outside_seen, s.leaving_since = leaving_since;
  s.log = std::move(log), s.tally = tally, s.peak_overlap = peak_overlap, s.overlap_peak = overlap_peak;
  s.energy0 = energy0, s.wall_work = wall_work, s.wall_power = wall_power, s.budget0 = budget0;
  s.removed_energy = removed_energy;
  s.fixed_particles = std::move(fixed_particles);
  s.asleep_count = asleep_count, s.asleep_at_prepare = asleep_at_prepare;
  s.phase = phase;
  s.kick_pending = false;
}

}  // namespace recoat
