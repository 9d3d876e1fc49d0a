// The service core without HTTP: admission, the restart policy and a graceful stop, against a
// JobStore in a temporary folder. Jobs are the two-sphere custom collision (milliseconds).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "job_service.hpp"

namespace recoat::server {
namespace {
namespace fs = std::filesystem;

std::string collision_spec(double duration = 4e-4) {
  std::ifstream in(RECOAT_EXAMPLES "/custom-collision.json");
  std::stringstream s;
  s << in.rdbuf();
  auto doc = nlohmann::json::parse(s.str());
  doc["duration"] = duration;
  return doc.dump();
}

struct TempDir {
  fs::path path = fs::temp_directory_path() /
                  ("recoat-job-service-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  ~TempDir() { fs::remove_all(path); }
};

JobRecord wait_finished(JobService& s, const std::string& id) {
  for (int i = 0; i < 2000; ++i) {
    auto j = s.get(id);
    if (j && is_finished(j->state)) return *j;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ADD_FAILURE() << "job " << id << " did not finish";
  return {};
}

// A row as a server that died during its run would leave it.
JobRecord interrupted_row(const fs::path& data, const std::string& id, int attempts) {
  fs::create_directories(data / "jobs" / (id + ".partial"));
  JobStore store(data / "jobs.db");
  JobRecord j;
  j.id = id;
  j.kind = "custom";
  j.spec = collision_spec();
  j.spec_hash = "0";
  j.created = "2026-12-13T00:00:00.000Z";
  store.insert_unless_key_exists(j);
  j.state = JobState::running;
  j.attempts = attempts;
  store.save(j);
  return j;
}

TEST(JobService, RunsAJobAndRecordsItsManifest) {
  TempDir d;
  JobService s({.data_dir = d.path, .job_threads = 1});
  const auto sub = s.submit(collision_spec(), "");
  ASSERT_TRUE(sub.created);
  const JobRecord j = wait_finished(s, sub.job.id);
  EXPECT_EQ(j.state, JobState::succeeded) << j.error;
  EXPECT_EQ(j.attempts, 1);
  const auto files = nlohmann::json::parse(j.files);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"diagnostics.json", "particles.csv", "trajectory-particles.xmf", "trajectory.h5"}));
  for (const auto& f : files)
    EXPECT_EQ(fs::file_size(s.job_folder(j.id) / f["name"].get<std::string>()), f["size"].get<std::uintmax_t>());
}

TEST(JobService, RestartRequeuesAnInterruptedJobAndFailsOneInterruptedTooOften) {
  TempDir d;
  interrupted_row(d.path, "00000000000000aa", 1);
  interrupted_row(d.path, "00000000000000bb", 3);  // max_attempts = 3
  JobService s({.data_dir = d.path, .job_threads = 1, .max_attempts = 3});
  const JobRecord again = wait_finished(s, "00000000000000aa");
  EXPECT_EQ(again.state, JobState::succeeded) << again.error;
  EXPECT_EQ(again.attempts, 2);
  const JobRecord given_up = *s.get("00000000000000bb");
  EXPECT_EQ(given_up.state, JobState::failed);
  EXPECT_NE(given_up.error.find("max_attempts"), std::string::npos) << given_up.error;
  EXPECT_FALSE(fs::exists(d.path / "jobs" / "00000000000000aa.partial"));
  EXPECT_FALSE(fs::exists(d.path / "jobs" / "00000000000000bb.partial"));
}

TEST(JobService, StopPutsARunningJobBackInTheQueue) {
  TempDir d;
  std::string id;
  {
    JobService s({.data_dir = d.path, .job_threads = 1});
    id = s.submit(collision_spec(4.0), "").job.id;  // 4e7 steps: runs until stopped
    for (int i = 0; i < 500 && s.get(id)->state != JobState::running; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_EQ(s.get(id)->state, JobState::running);
    s.stop();
    EXPECT_EQ(s.get(id)->state, JobState::queued);
  }
  JobStore store(d.path / "jobs.db");
  EXPECT_EQ(store.get(id)->state, JobState::queued);
  EXPECT_EQ(store.get(id)->attempts, 1);
}

TEST(JobService, RefusesWhatItCannotRun) {
  TempDir d;
  JobService s({.data_dir = d.path, .workers = 1, .job_threads = 1, .max_queue = 1, .max_simulated_time = 20});
  auto kind_of = [&](const std::string& body, const std::string& key = "") {
    try {
      s.submit(body, key);
    } catch (const ServiceError& e) {
      return static_cast<int>(e.kind);
    }
    return -1;
  };
  EXPECT_EQ(kind_of("[1]"), ServiceError::bad_request);
  EXPECT_EQ(kind_of(R"({"kind": "recoating", "bed": {"length": -1}})"), ServiceError::invalid_spec);
  EXPECT_EQ(kind_of(collision_spec(30.0)), ServiceError::invalid_spec);  // over max_simulated_time
  const std::string busy = collision_spec(10.0);
  ASSERT_EQ(kind_of(busy, "a"), -1);  // runs
  for (int i = 0; i < 500 && s.counts().running == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(kind_of(collision_spec(9.0)), -1);  // queued: the queue is now full
  EXPECT_EQ(kind_of(collision_spec(8.0)), ServiceError::queue_full);
  EXPECT_EQ(kind_of(busy, "a"), -1);  // a replay is answered even when the queue is full
  EXPECT_EQ(kind_of(collision_spec(8.0), "a"), ServiceError::conflict);
  s.stop();
}

}  // namespace
}  // namespace recoat::server
