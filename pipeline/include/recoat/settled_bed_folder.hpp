#pragma once
// The settled-bed cache on disk: a SettledBedStore (engine, recoating.hpp) keeping one file per
// settling key in a folder, named by the key's SHA-256. `recoat run --settled-beds DIR` and the
// server (DATA/settled-beds) use it, so runs and sweeps that differ only after the first settle
// (blade, bed, dose, layer thickness) skip it.
#include <filesystem>
#include <optional>
#include <string>

#include "recoat/recoating.hpp"

namespace recoat {

class SettledBedFolder : public SettledBedStore {
 public:
  explicit SettledBedFolder(std::filesystem::path dir);
  // A missing, truncated or foreign file (its stored key differs) is a miss, never an error.
  std::optional<SettledBed> load(const std::string& key) override;
  // Written under a unique temporary name and renamed: concurrent writers of one key are safe.
  // An I/O failure only loses the cache entry (the run goes on).
  void save(const std::string& key, const SettledBed& bed) override;
  std::filesystem::path file_for(const std::string& key) const;

 private:
  std::filesystem::path dir_;
};

}  // namespace recoat
