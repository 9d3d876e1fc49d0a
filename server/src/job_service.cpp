#include "job_service.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <random>

#include <nlohmann/json.hpp>

#include "local_executor.hpp"
#include "log.hpp"
#include "recoat/run_spec.hpp"
#include "run_errors.hpp"
#include "recoat/sha256.hpp"

namespace recoat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string describe(const std::vector<FieldError>& errors) { return describe_field_errors(errors); }

// The folder's files (no hidden temporaries) with their sizes and SHA-256, by name.
json manifest_of(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') files.push_back(e.path());
  std::sort(files.begin(), files.end());
  json list = json::array();
  for (const auto& f : files)
    list.push_back({{"name", f.filename().string()}, {"size", fs::file_size(f)}, {"sha256", sha256_file_hex(f)}});
  return list;
}

std::string number(double x) { return short_number(x); }

}  // namespace

JobService::JobService(ServiceConfig config, std::unique_ptr<Executor> executor)
    : config_(std::move(config)),
      store_((fs::create_directories(config_.data_dir / "jobs"), config_.data_dir / "jobs.db")),
      executor_(std::move(executor)) {
  if (config_.workers < 1) config_.workers = 1;
  if (config_.job_threads <= 0)
    config_.job_threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / config_.workers);
  if (!executor_)
    executor_ = std::make_unique<LocalExecutor>(LocalExecutorConfig{
        config_.job_threads, config_.data_dir / "settled-beds", config_.settled_beds_max_bytes, config_.max_run_seconds,
        config_.checkpoint_seconds});
  recover();
  for (int i = 0; i < config_.workers; ++i) workers_.emplace_back([this] { worker_loop(); });
}

JobService::~JobService() { stop(); }

void JobService::recover() {
  // Runs that go on in the executor (Slurm) are followed again, not restarted; the rest of the
  // jobs found running were cut short with the last server.
  std::vector<JobRecord> reattached;
  std::set<std::string> keep;
  for (auto state : {JobState::running, JobState::queued})
    for (auto& job : store_.list(state, 0, 1 << 30)) {
      if (job.executor_ref.empty()) continue;
      if (executor_->can_reattach()) {
        reattached.push_back(job);
        keep.insert(job.id + ".partial");
      } else {
        job.executor_ref.clear();  // the last server ran it elsewhere; this one cannot follow it
        store_.save(job);
      }
    }
  for (const auto& e : fs::directory_iterator(config_.data_dir / "jobs"))
    if (e.path().extension() == ".partial" && !keep.count(e.path().filename().string())) fs::remove_all(e.path());
  // Checkpoints are kept for the jobs that will run again (queued, or running and re-queued
  // below); any other is a leftover (say, of a job deleted while this server was down).
  std::set<std::string> waiting;
  for (auto state : {JobState::running, JobState::queued})
    for (const auto& job : store_.list(state, 0, 1 << 30)) waiting.insert(job.id + ".checkpoint");
  for (const auto& e : fs::directory_iterator(config_.data_dir / "jobs"))
    if (e.path().extension() == ".checkpoint" && !waiting.count(e.path().filename().string())) {
      std::error_code ec;
      fs::remove(e.path(), ec);
    }
  for (auto& job : store_.list(JobState::running, 0, 1 << 30)) {
    if (keep.count(job.id + ".partial")) continue;
    if (job.attempts >= config_.max_attempts) {
      job.finished = utc_now_iso8601();
      transition(job, JobState::failed,
                 "the server stopped during each of this job's " + std::to_string(job.attempts) +
                     " runs; not retried (max_attempts)");
    } else {
      job.progress = 0;
      job.stage.clear();
      transition(job, JobState::queued, "the server stopped during the run; re-queued");
    }
  }
  std::sort(reattached.begin(), reattached.end(), [](const auto& a, const auto& b) { return a.seq < b.seq; });
  for (const auto& job : reattached) {
    queue_.push_back(job.id);
    reattach_.insert(job.id);
  }
  for (const auto& job : store_.list(JobState::queued, 0, 1 << 30))
    if (!reattach_.count(job.id)) queue_.push_back(job.id);
  log_event("recovered", {{"queued", queue_.size() - reattach_.size()}, {"reattached", reattach_.size()},
                          {"executor", executor_->name()}});
}

void JobService::transition(JobRecord& job, JobState to, const std::string& why) {
  const JobState from = job.state;
  job.state = to;
  if (to == JobState::failed) job.error = why;
  store_.save(job);
  json f = {{"job", job.id}, {"from", to_string(from)}, {"to", to_string(to)}};
  if (!why.empty()) f["reason"] = why;
  log_event("job", f);
  // An ended job is never run again: its checkpoint (kept for a re-queued run) goes.
  if (to == JobState::succeeded || to == JobState::failed || to == JobState::cancelled) {
    std::error_code ec;
    fs::remove(checkpoint_of(config_.data_dir / "jobs" / (job.id + ".partial")), ec);
  }
}

std::string JobService::new_id() {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
  return buf;
}

JobService::Submitted JobService::submit(const std::string& body, const std::string& key) {
  json doc;
  try {
    doc = parse_spec_document(body);
  } catch (const InvalidScene& e) {  // not JSON, a duplicate key, a number beyond a double
    throw ServiceError(ServiceError::bad_request, "The body is not a valid JSON spec", describe(e.errors()), e.errors());
  }
  if (!doc.is_object())
    throw ServiceError(ServiceError::bad_request, "The body is not a JSON object", "a spec is a JSON object",
                       {{"(document)", doc.type_name(), "a JSON object"}});
  if (key.size() > 200)
    throw ServiceError(ServiceError::bad_request, "Idempotency-Key too long", "at most 200 characters",
                       {{"Idempotency-Key", std::to_string(key.size()) + " characters", "1..200 characters"}});
  SpecPlan plan;
  try {
    plan = plan_spec(doc);
  } catch (const InvalidScene& e) {
    throw ServiceError(ServiceError::invalid_spec, "The spec is invalid", describe(e.errors()), e.errors());
  }
  std::vector<FieldError> limits;
  if (plan.particles > config_.max_particles)
    limits.push_back({plan.kind == "custom" ? "particles" : "powder.particles", std::to_string(plan.particles),
                      "at most " + std::to_string(config_.max_particles) + " particles on this server (--max-particles)"});
  if (plan.max_simulated_time > config_.max_simulated_time)
    // Named by the field that bounds most of it: three settles of up to max_settle_time each.
    limits.push_back({plan.kind == "custom" ? "duration" : "process.max_settle_time",
                      "up to " + number(plan.max_simulated_time) + " s of simulated time (settles, dose and spread)",
                      "at most " + number(config_.max_simulated_time) + " s on this server (--max-simulated-time)"});
  if (!(plan.max_particle_steps <= config_.max_particle_steps)) {  // NaN is over, too
    // Named where the user can lower it: the time step if the spec sets one, else the particles.
    const bool own_step = doc.contains("numerics") && doc["numerics"].is_object() &&
                          doc["numerics"].contains("time_step") && doc["numerics"]["time_step"] != 0;
    limits.push_back({own_step ? "numerics.time_step" : (plan.kind == "custom" ? "particles" : "powder.particles"),
                      std::to_string(plan.particles) + " particles x up to " + number(plan.max_steps) + " steps of " +
                          number(plan.time_step) + " s = " + number(plan.max_particle_steps) + " particle-steps",
                      "at most " + number(config_.max_particle_steps) +
                          " particle-steps on this server (--max-particle-steps): this job plans " +
                          number(plan.max_particle_steps / config_.max_particle_steps) + " times as much"});
  }
  if (!limits.empty())
    throw ServiceError(ServiceError::invalid_spec, "The job exceeds this server's limits", describe(limits), limits);

  JobRecord job;
  job.kind = plan.kind;
  job.name = plan.name;
  job.spec = body;
  job.spec_hash = sha256_hex(doc.dump());  // object keys sorted: the canonical form
  job.idempotency_key = key;
  job.particles = static_cast<std::int64_t>(plan.particles);

  std::lock_guard lock(mutex_);  // one submission at a time: the key check, the queue bound, the insert
  if (!key.empty()) {
    if (auto existing = store_.find_by_key(key)) {
      if (existing->spec_hash != job.spec_hash)
        throw ServiceError(ServiceError::conflict, "Idempotency-Key reused with another spec",
                           "job " + existing->id + " was submitted with this key and a different body");
      return {*existing, false};
    }
  }
  if (stopping_) throw ServiceError(ServiceError::queue_full, "The server is stopping", "try again shortly");
  if (queue_.size() >= config_.max_queue)
    throw ServiceError(ServiceError::queue_full, "The queue is full",
                       std::to_string(queue_.size()) + " jobs are queued (--max-queue " +
                           std::to_string(config_.max_queue) + ")");
  job.id = new_id();
  job.created = utc_now_iso8601();
  try {
    if (auto existing = store_.insert_unless_key_exists(job)) return {*existing, false};
  } catch (const std::exception& e) {
    log_event("error", {{"where", "submit"}, {"what", e.what()}});
    throw ServiceError(ServiceError::queue_full, "The job store cannot take the job",
                       "the job could not be recorded (is the data folder's disk full?); retry later");
  }
  queue_.push_back(job.id);
  log_event("job", {{"job", job.id}, {"to", "queued"}, {"kind", job.kind}, {"particles", job.particles}});
  wake_.notify_one();
  return {job, true};
}

std::optional<JobRecord> JobService::get(const std::string& id) {
  auto job = store_.get(id);
  if (job && (job->state == JobState::running || job->state == JobState::queued)) {
    std::shared_ptr<Running> r;
    {
      std::lock_guard lock(mutex_);
      if (auto it = running_.find(id); it != running_.end()) r = it->second;
    }
    if (r) {
      std::lock_guard lock(r->mutex);
      job->progress = r->progress;
      job->stage = r->stage;
    }
  }
  return job;
}

JobPage JobService::list(const std::string& state, const std::string& limit_text, const std::string& token) {
  std::optional<JobState> st;
  if (!state.empty()) {
    st = parse_job_state(state);
    if (!st)
      throw ServiceError(ServiceError::bad_request, "Unknown state", "state = " + state,
                         {{"state", state, "one of queued, running, succeeded, failed, cancelled"}});
  }
  auto parse_int = [](const std::string& s, std::int64_t& v) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
  };
  std::int64_t limit = 50, after = 0;
  if (!limit_text.empty() && (!parse_int(limit_text, limit) || limit < 1 || limit > 1000))
    throw ServiceError(ServiceError::bad_request, "Bad limit", "limit = " + limit_text, {{"limit", limit_text, "an integer 1..1000"}});
  if (!token.empty() && (!parse_int(token, after) || after < 0))
    throw ServiceError(ServiceError::bad_request, "Bad page token", "page_token = " + token,
                       {{"page_token", token, "a next_page_token from an earlier page"}});
  JobPage page;
  page.jobs = store_.list(st, after, static_cast<int>(limit + 1));
  if (page.jobs.size() > static_cast<std::size_t>(limit)) {
    page.jobs.resize(static_cast<std::size_t>(limit));
    page.next_page_token = std::to_string(page.jobs.back().seq);
  }
  for (auto& j : page.jobs)
    if (j.state == JobState::running)
      if (auto live = get(j.id)) j = *live;
  return page;
}

JobService::Removal JobService::cancel_or_delete(const std::string& id) {
  std::unique_lock lock(mutex_);
  auto job = store_.get(id);
  if (!job) throw ServiceError(ServiceError::not_found, "No such job", "job " + id + " does not exist");
  if (auto it = running_.find(id); it != running_.end()) {
    it->second->cancel = true;
    log_event("job", {{"job", id}, {"cancel_requested", true}});
    return Removal::cancel_requested;
  }
  if (reattach_.count(id)) {
    // Its run goes on in the executor (Slurm) and no worker follows it yet: the worker that takes
    // it cancels it there (scancel), then the job turns `cancelled`.
    cancel_on_pickup_.insert(id);
    log_event("job", {{"job", id}, {"cancel_requested", true}, {"on_pickup", true}});
    return Removal::cancel_requested;
  }
  if (job->state == JobState::queued) {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    job->finished = utc_now_iso8601();
    transition(*job, JobState::cancelled);
    return Removal::cancelled;
  }
  std::error_code ec;
  fs::remove_all(job_folder(id), ec);
  fs::remove(config_.data_dir / "jobs" / (id + ".slurm.log"), ec);  // a failed Slurm run's log
  store_.remove(id);
  log_event("job", {{"job", id}, {"deleted", true}});
  return Removal::deleted;
}

fs::path JobService::job_folder(const std::string& id) const { return config_.data_dir / "jobs" / id; }

JobService::Counts JobService::counts() {
  std::lock_guard lock(mutex_);
  return {queue_.size(), running_.size()};
}

void JobService::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
    for (auto& [id, r] : running_) {
      r->interrupted = true;
      r->cancel = true;
    }
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
  workers_.clear();
}

void JobService::worker_loop() {
  for (;;) {
    std::string id;
    bool reattach = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      id = queue_.front();
      queue_.pop_front();
      reattach = reattach_.erase(id) > 0;
      running_[id] = std::make_shared<Running>();
      if (cancel_on_pickup_.erase(id)) running_[id]->cancel = true;  // DELETEd while it waited here
    }
    try {
      auto job = store_.get(id);
      if (job && (job->state == JobState::queued || (reattach && job->state == JobState::running)))
        run_job(*job, reattach);
    } catch (const std::exception& e) {
      // The store could not be written (a full disk, say): the job keeps its last saved state
      // (a `running` one is re-queued at the next start) and this worker goes on.
      log_event("error", {{"job", id}, {"where", "worker"}, {"what", e.what()}});
    }
    std::lock_guard lock(mutex_);
    const bool again = running_.at(id)->requeue;
    running_.erase(id);
    if (again && !stopping_) {  // stopping: the next start queues it from the store
      queue_.push_back(id);
      wake_.notify_one();
    }
  }
}

// Back to `queued` (or failed after max_attempts); true: the worker queues it again once it has
// let go of the job (worker_loop), so no second worker can take it while this one holds it.
bool JobService::requeue(JobRecord& job, const std::string& why) {
  job.progress = 0;
  job.stage.clear();
  job.executor_ref.clear();
  if (job.attempts >= config_.max_attempts) {
    job.finished = utc_now_iso8601();
    transition(job, JobState::failed,
               job.attempts == 1 ? why + "; not retried (max_attempts 1)"
                                 : why + " during each of this job's " + std::to_string(job.attempts) +
                                       " runs; not retried (max_attempts)");
    return false;
  }
  transition(job, JobState::queued, why + "; re-queued");
  return true;
}

void JobService::run_job(JobRecord job, bool reattach) {
  std::shared_ptr<Running> r;
  {
    std::lock_guard lock(mutex_);
    r = running_.at(job.id);
  }
  const fs::path partial = config_.data_dir / "jobs" / (job.id + ".partial"), folder = job_folder(job.id);
  auto last_save = std::chrono::steady_clock::now();
  RunHooks hooks;
  hooks.submitted = [&](const std::string& ref) {
    job.attempts += 1;
    job.executor_ref = ref;
    job.progress = 0;
    job.error.clear();
    store_.save(job);
  };
  hooks.started = [&] {
    job.started = utc_now_iso8601();
    transition(job, JobState::running);
  };
  hooks.progress = [&](double overall, const std::string& stage) {
    {
      std::lock_guard lock(r->mutex);
      r->progress = overall;
      r->stage = stage;
    }
    if (std::chrono::steady_clock::now() - last_save > std::chrono::seconds(2)) {
      store_.save_progress(job.id, overall, stage);
      last_save = std::chrono::steady_clock::now();
    }
  };
  hooks.keep_going = [&] { return !r->cancel; };
  hooks.interrupted = [&] { return r->interrupted.load(); };
  if (!reattach) {
    std::error_code ec;
    fs::remove_all(partial, ec);
  }
  const RunEnd end = reattach ? executor_->reattach(job, partial, hooks) : executor_->run(job, partial, hooks);
  switch (end.kind) {
    case RunEnd::succeeded: {
      job.files = manifest_of(partial).dump();
      std::error_code ec;
      fs::remove_all(folder, ec);
      fs::rename(partial, folder);
      job.metrics = end.metrics;
      job.summary = end.summary;
      job.wall_time = end.wall_time;
      job.progress = 1.0;
      job.stage = "done";
      if (job.started.empty()) job.started = utc_now_iso8601();  // ran while no server followed it
      job.finished = utc_now_iso8601();
      transition(job, JobState::succeeded);
      return;
    }
    case RunEnd::failed:
      job.finished = utc_now_iso8601();
      transition(job, JobState::failed, end.error);
      return;
    case RunEnd::stopped:
      if (r->interrupted) {
        job.progress = 0;
        job.stage.clear();
        job.executor_ref.clear();
        transition(job, JobState::queued, "the server stopped during the run; re-queued");
      } else {
        job.finished = utc_now_iso8601();
        transition(job, JobState::cancelled);
      }
      return;
    case RunEnd::detached:
      log_event("job", {{"job", job.id}, {"left_running", job.executor_ref}});
      return;
    case RunEnd::lost:
      r->requeue = requeue(job, !end.error.empty() ? end.error
                                                   : std::string("the ") + executor_->name() +
                                                         " executor no longer knows run " + job.executor_ref +
                                                         ", which left no result");
      return;
  }
}

}  // namespace recoat::server
