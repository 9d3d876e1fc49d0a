#pragma once
// The settled-bed cache on disk: a SettledBedStore (engine, recoating.hpp) keeping one file per
// settling key in a folder, named by the key's SHA-256. `recoat run --settled-beds DIR` and the
// server (DATA/settled-beds) use it, so runs and sweeps that differ only after the first settle
// (blade, bed, dose, layer thickness) skip it.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "recoat/recoating.hpp"

namespace recoat {

// The folder holds at most max_bytes of beds (a 21,000-particle bed is about 3 MB): after a save,
// the least recently used other beds are deleted until the rest fit. A hit counts as a use.
class SettledBedFolder : public SettledBedStore {
 public:
  static constexpr std::uintmax_t kDefaultMaxBytes = std::uintmax_t(1) << 30;  // 1 GiB
  explicit SettledBedFolder(std::filesystem::path dir, std::uintmax_t max_bytes = kDefaultMaxBytes);
  // A missing, truncated or foreign file (its stored key differs) is a miss, never an error.
  std::optional<SettledBed> load(const std::string& key) override;
  // Written under a unique temporary name and renamed: concurrent writers of one key are safe.
  // An I/O failure only loses the cache entry (the run goes on).
  void save(const std::string& key, const SettledBed& bed) override;
  std::filesystem::path file_for(const std::string& key) const;

 private:
  void evict_beyond_limit(const std::filesystem::path& keep);
  std::filesystem::path dir_;
  std::uintmax_t max_bytes_;
};

}  // namespace recoat
