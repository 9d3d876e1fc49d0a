#include "recoat/settled_bed_folder.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <type_traits>
#include <vector>

#include "recoat/atomic_file.hpp"
#include "recoat/sha256.hpp"

namespace recoat {
namespace fs = std::filesystem;

namespace {
// Layout (native byte order, this build only): magic, key, scalars, warnings, then one array per
// snapshot field, then the end magic. Doubles are stored bit for bit, so a loaded bed is the
// computed one exactly.
constexpr char kMagic[] = "recoat settled bed 1\n";
constexpr char kEnd[] = "end\n";

struct Writer {
  std::string bytes;
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void text(const std::string& s) {
    pod(static_cast<std::uint64_t>(s.size()));
    bytes += s;
  }
  void item(const Vec3& v) {
    for (int k = 0; k < 3; ++k) pod(v[k]);
  }
  template <class T>
  void item(const T& v) {
    pod(v);
  }
  template <class T>
  void array(const std::vector<T>& a) {
    pod(static_cast<std::uint64_t>(a.size()));
    for (const T& v : a) item(v);
  }
};

struct Reader {
  const std::string& bytes;
  std::size_t at = 0;
  bool ok = true;
  template <class T>
  T pod() {
    T v{};
    if (at + sizeof v > bytes.size()) return ok = false, v;
    std::memcpy(&v, bytes.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string text() {
    const auto n = pod<std::uint64_t>();
    if (!ok || n > bytes.size() - at) return ok = false, std::string();
    std::string s = bytes.substr(at, n);
    at += n;
    return s;
  }
  template <class T>
  T item() {
    if constexpr (std::is_same_v<T, Vec3>) {
      Vec3 v;
      for (int k = 0; k < 3; ++k) v[k] = pod<double>();
      return v;
    } else {
      return pod<T>();
    }
  }
  template <class T, std::size_t Size = std::is_same_v<T, Vec3> ? 3 * sizeof(double) : sizeof(T)>
  std::vector<T> array(std::uint64_t expect) {
    const auto n = pod<std::uint64_t>();
    if (!ok || n != expect || n > (bytes.size() - at) / Size) return ok = false, std::vector<T>();
    std::vector<T> a(n);
    for (auto& v : a) v = item<T>();
    return a;
  }
};
}  // namespace

SettledBedFolder::SettledBedFolder(fs::path dir, std::uintmax_t max_bytes) : dir_(std::move(dir)), max_bytes_(max_bytes) {}

fs::path SettledBedFolder::file_for(const std::string& key) const { return dir_ / (sha256_hex(key) + ".bed"); }

std::optional<SettledBed> SettledBedFolder::load(const std::string& key) {
  std::ifstream in(file_for(key), std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string bytes = buf.str();
  Reader r{bytes};
  const std::size_t magic = sizeof kMagic - 1;
  if (bytes.compare(0, magic, kMagic) != 0) return std::nullopt;
  r.at = magic;
  if (r.text() != key || !r.ok) return std::nullopt;
  SettledBed bed;
  bed.time = r.pod<double>();
  bed.steps = r.pod<std::uint64_t>();
  bed.peak_overlap = r.pod<double>();
  bed.particles_placed = r.pod<std::uint64_t>();
  const auto warnings = r.pod<std::uint64_t>();
  for (std::uint64_t k = 0; r.ok && k < warnings && k < 1000; ++k) bed.warnings.push_back(r.text());
  const auto n = r.pod<std::uint64_t>();
  if (!r.ok) return std::nullopt;
  ParticleSnapshot& p = bed.particles;
  p.id = r.array<std::uint64_t>(n);
  p.material = r.array<int>(n);
  p.radius = r.array<double>(n);
  p.position = r.array<Vec3>(n);
  p.velocity = r.array<Vec3>(n);
  p.angular_velocity = r.array<Vec3>(n);
  p.force = r.array<Vec3>(n);
  p.torque = r.array<Vec3>(n);
  if (!r.ok || bytes.compare(r.at, std::string::npos, kEnd) != 0) return std::nullopt;
  std::error_code ec;  // a use: the bed moves to the back of the eviction order
  fs::last_write_time(file_for(key), fs::file_time_type::clock::now(), ec);
  return bed;
}

void SettledBedFolder::save(const std::string& key, const SettledBed& bed) {
  Writer w;
  w.bytes = kMagic;
  w.text(key);
  w.pod(bed.time);
  w.pod(bed.steps);
  w.pod(bed.peak_overlap);
  w.pod(static_cast<std::uint64_t>(bed.particles_placed));
  w.pod(static_cast<std::uint64_t>(bed.warnings.size()));
  for (const auto& s : bed.warnings) w.text(s);
  const ParticleSnapshot& p = bed.particles;
  w.pod(static_cast<std::uint64_t>(p.size()));
  w.array(p.id);
  w.array(p.material);
  w.array(p.radius);
  w.array(p.position);
  w.array(p.velocity);
  w.array(p.angular_velocity);
  w.array(p.force);
  w.array(p.torque);
  w.bytes += kEnd;
  std::error_code ec;
  fs::create_directories(dir_, ec);
  const fs::path dst = file_for(key);
  try {
    write_file_atomically(dst, w.bytes);
  } catch (const std::runtime_error&) {
    return;
  }
  evict_beyond_limit(dst);
}

void SettledBedFolder::evict_beyond_limit(const fs::path& keep) {
  struct Entry {
    fs::file_time_type used;
    fs::path path;
    std::uintmax_t bytes;
  };
  std::vector<Entry> beds;
  std::uintmax_t total = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() != ".bed") continue;
    std::error_code e1, e2;
    const auto bytes = it->file_size(e1);
    const auto used = it->last_write_time(e2);
    if (e1 || e2) continue;  // deleted meanwhile by another process
    total += bytes;
    if (it->path() != keep) beds.push_back({used, it->path(), bytes});
  }
  std::sort(beds.begin(), beds.end(), [](const Entry& a, const Entry& b) {
    return a.used != b.used ? a.used < b.used : a.path < b.path;
  });
  for (const Entry& e : beds) {
    if (total <= max_bytes_) break;
    if (fs::remove(e.path, ec)) total -= e.bytes;
  }
}

}  // namespace recoat
