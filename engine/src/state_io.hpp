#pragma once
// The byte format of checkpoints (Simulation::save_state, the recoating run's checkpoint):
// plain values and arrays copied as they lie in memory, each array after its length. Only this
// machine kind reads what it wrote (a checkpoint is a job's own, never an exchange format); the
// reader checks every length against what is left, so damaged bytes fail as
// std::invalid_argument, never as a crash or a huge allocation.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "recoat/scene.hpp"
#include "recoat/simulation.hpp"

namespace recoat::detail {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 is three packed doubles");

template <class T>
constexpr bool kPlain = std::is_trivially_copyable_v<T> || std::is_same_v<T, Vec3>;

class StateWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(kPlain<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void put(const std::vector<T>& a) {
    static_assert(kPlain<T>);
    put<std::uint64_t>(a.size());
    out_.append(reinterpret_cast<const char*>(a.data()), a.size() * sizeof(T));
  }
  void put(const std::string& s) {
    put<std::uint64_t>(s.size());
    out_.append(s);
  }
  void put(const Wall& w) {
    put(w.name);
    put<std::uint8_t>(static_cast<std::uint8_t>(w.shape.index()));
    if (const auto* p = std::get_if<Plane>(&w.shape)) put(p->point), put(p->normal);
    else put(std::get<Box>(w.shape).lo), put(std::get<Box>(w.shape).hi);
    put(w.velocity);
    put(w.interaction);
  }
  void put(const RemovedParticle& r) { put(r.id), put(r.position), put(r.velocity), put(r.radius), put(r.time); }
  void put(const ParticleSnapshot& s) {
    put(s.id), put(s.position), put(s.velocity), put(s.angular_velocity), put(s.force), put(s.torque);
    put(s.radius), put(s.material);
  }
  template <class T>
  void put_each(const std::vector<T>& a) {
    put<std::uint64_t>(a.size());
    for (const auto& x : a) put(x);
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class StateReader {
 public:
  explicit StateReader(std::string_view in) : in_(in) {}
  template <class T>
  void get(T& v) {
    static_assert(kPlain<T>);
    std::memcpy(static_cast<void*>(&v), take(sizeof(T)), sizeof(T));
  }
  template <class T>
  T get() {
    T v;
    get(v);
    return v;
  }
  template <class T>
  void get(std::vector<T>& a) {
    static_assert(kPlain<T>);
    const auto n = count(sizeof(T));
    a.resize(n);
    if (n) std::memcpy(static_cast<void*>(a.data()), take(n * sizeof(T)), n * sizeof(T));
  }
  void get(std::string& s) {
    const auto n = count(1);
    s.assign(take(n), n);
  }
  void get(Wall& w) {
    get(w.name);
    const auto kind = get<std::uint8_t>();
    if (kind > 1) fail("wall shape");
    if (kind == 0) {
      Plane p;
      get(p.point), get(p.normal);
      w.shape = p;
    } else {
      Box b;
      get(b.lo), get(b.hi);
      w.shape = b;
    }
    get(w.velocity);
    get(w.interaction);
  }
  void get(RemovedParticle& r) { get(r.id), get(r.position), get(r.velocity), get(r.radius), get(r.time); }
  void get(ParticleSnapshot& s) {
    get(s.id), get(s.position), get(s.velocity), get(s.angular_velocity), get(s.force), get(s.torque);
    get(s.radius), get(s.material);
  }
  template <class T>
  void get_each(std::vector<T>& a) {
    const auto n = count(1);  // every element takes at least a byte
    a.assign(n, T{});
    for (auto& x : a) get(x);
  }
  // A count of elements of at least min_size bytes each, checked against what is left.
  std::size_t get_count(std::size_t min_size) { return count(min_size); }
  bool done() const { return pos_ == in_.size(); }
  [[noreturn]] static void fail(const std::string& what) {
    throw std::invalid_argument("damaged checkpoint (" + what + ")");
  }

 private:
  const char* take(std::size_t n) {
    if (n > in_.size() - pos_) fail("truncated");
    const char* p = in_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::size_t count(std::size_t element_size) {
    const auto n = get<std::uint64_t>();
    if (n > (in_.size() - pos_) / element_size) fail("a length beyond the end");
    return static_cast<std::size_t>(n);
  }
  std::string_view in_;
  std::size_t pos_ = 0;
};

}  // namespace recoat::detail
