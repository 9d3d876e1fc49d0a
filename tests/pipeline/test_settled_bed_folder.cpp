// The settled-bed cache on disk: a saved bed loads back bit for bit; damaged or foreign files
// are misses, never errors.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>

#include "recoat/settled_bed_folder.hpp"

namespace recoat {
namespace {
namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("recoat-beds-" + std::to_string(std::random_device{}()));
  fs::create_directories(d);
  return d;
}

SettledBed sample_bed() {
  SettledBed b;
  b.time = 0.0123456789012345;
  b.steps = 3201;
  b.peak_overlap = 0.17;
  b.particles_placed = 4;
  b.warnings = {"settle: not settled after max_settle_time (rms speed 0.003 m/s)"};
  for (int i = 0; i < 3; ++i) {
    b.particles.id.push_back(10 + i);
    b.particles.material.push_back(0);
    b.particles.radius.push_back(1.1e-5 + i * 1e-7);
    b.particles.position.push_back(Vec3(1.0 / 3 + i, -2e-4, 3e-5 * i));
    b.particles.velocity.push_back(Vec3(1e-3, 0, -2e-3 * i));
    b.particles.angular_velocity.push_back(Vec3(0.1, 0.2, 0.3 + i));
    b.particles.force.push_back(Vec3(1e-9, 2e-9, 3e-9));
    b.particles.torque.push_back(Vec3(-1e-14, 0, 1e-14));
  }
  return b;
}

TEST(SettledBedFolder, SavedBedLoadsBackExactly) {
  const fs::path dir = temp_dir() / "beds";  // created on save
  SettledBedFolder store(dir);
  EXPECT_FALSE(store.load("key one").has_value());
  const SettledBed b = sample_bed();
  store.save("key one", b);
  const auto got = store.load("key one");
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->time, b.time);
  EXPECT_EQ(got->steps, b.steps);
  EXPECT_EQ(got->peak_overlap, b.peak_overlap);
  EXPECT_EQ(got->particles_placed, b.particles_placed);
  EXPECT_EQ(got->warnings, b.warnings);
  EXPECT_EQ(got->particles.id, b.particles.id);
  EXPECT_EQ(got->particles.radius, b.particles.radius);
  EXPECT_EQ(got->particles.position, b.particles.position);
  EXPECT_EQ(got->particles.velocity, b.particles.velocity);
  EXPECT_EQ(got->particles.angular_velocity, b.particles.angular_velocity);
  EXPECT_EQ(got->particles.torque, b.particles.torque);
  EXPECT_FALSE(store.load("key two").has_value());
  // No temporary files are left beside the entry.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
  fs::remove_all(dir.parent_path());
}

TEST(SettledBedFolder, TruncatedOrForeignFilesAreMisses) {
  const fs::path dir = temp_dir();
  SettledBedFolder store(dir);
  store.save("key one", sample_bed());
  const fs::path file = store.file_for("key one");
  const auto size = fs::file_size(file);
  // Another key's content under this key's name (a hash collision): the stored key differs.
  fs::copy_file(file, store.file_for("key two"));
  EXPECT_FALSE(store.load("key two").has_value());
  for (std::uintmax_t cut : {std::uintmax_t{0}, std::uintmax_t{10}, size / 2, size - 1}) {
    fs::resize_file(file, cut);
    EXPECT_FALSE(store.load("key one").has_value()) << "truncated to " << cut;
    store.save("key one", sample_bed());
  }
  {
    std::ofstream(file, std::ios::binary | std::ios::app) << "trailing";
  }
  EXPECT_FALSE(store.load("key one").has_value());
  fs::remove_all(dir);
}

// The folder keeps at most its byte limit: a save evicts the least recently used other beds,
// and a hit counts as a use.
TEST(SettledBedFolder, EvictsLeastRecentlyUsedBeyondItsLimit) {
  const fs::path dir = temp_dir();
  const auto one_bed = [&] {
    SettledBedFolder probe(dir / "probe");
    probe.save("a", sample_bed());
    return fs::file_size(probe.file_for("a"));
  }();
  SettledBedFolder store(dir / "beds", 2 * one_bed + one_bed / 2);  // room for two
  store.save("a", sample_bed());
  store.save("b", sample_bed());
  // Pin the use order (file times may be coarse): a used long ago, b later.
  const auto now = fs::file_time_type::clock::now();
  fs::last_write_time(store.file_for("a"), now - std::chrono::hours(2));
  fs::last_write_time(store.file_for("b"), now - std::chrono::hours(1));
  ASSERT_TRUE(store.load("a").has_value());  // a hit: a is now the most recently used
  store.save("c", sample_bed());
  EXPECT_TRUE(fs::exists(store.file_for("a")));
  EXPECT_FALSE(fs::exists(store.file_for("b"))) << "the least recently used bed is evicted";
  EXPECT_TRUE(fs::exists(store.file_for("c")));
  // A limit below one bed keeps only the one just saved.
  SettledBedFolder tiny(dir / "beds", 1);
  tiny.save("d", sample_bed());
  std::size_t beds = 0;
  for (const auto& e : fs::directory_iterator(dir / "beds")) beds += e.path().extension() == ".bed";
  EXPECT_EQ(beds, 1u);
  EXPECT_TRUE(tiny.load("d").has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace recoat
