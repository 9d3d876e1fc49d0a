#include "slurm_executor.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "log.hpp"
#include "recoat/atomic_file.hpp"
#include "recoat/run_spec.hpp"
#include "run_errors.hpp"

namespace recoat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kRefPrefix = "slurm:";

// Slurm's job states, by what the executor does with them.
bool is_running(const std::string& s) { return s == "RUNNING" || s == "COMPLETING" || s == "STAGE_OUT"; }
// Only these end a job; any other state (one a newer Slurm adds, say) is followed as waiting.
bool is_finished(const std::string& s) {
  return s == "COMPLETED" || s == "CANCELLED" || s == "FAILED" || s == "TIMEOUT" || s == "NODE_FAIL" ||
         s == "OUT_OF_MEMORY" || s == "PREEMPTED" || s == "BOOT_FAIL" || s == "DEADLINE" || s == "SPECIAL_EXIT" ||
         s == "REVOKED";
}

std::string quoted(const std::string& s) {  // for the batch script (POSIX sh)
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string first_line(const std::string& s) {
  std::string line = s.substr(0, s.find('\n'));
  if (line.size() > 300) line = line.substr(0, 300) + "...";
  return line;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::optional<json> read_json(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) return std::nullopt;
  try {
    return json::parse(read_text(p));
  } catch (const json::exception&) {
    return std::nullopt;  // written atomically, so only a foreign file gets here
  }
}

// `scontrol show job -o ID`: its Key=Value fields; empty with *unknown set when Slurm says it
// does not know the job, empty with *unknown false when scontrol failed otherwise (retry later).
std::map<std::string, std::string> show_job(const std::string& id, bool* unknown = nullptr) {
  std::map<std::string, std::string> fields;
  const CommandResult r = run_command({"scontrol", "show", "job", "-o", id});
  if (unknown) *unknown = !r.ok() && (r.err + r.out).find("Invalid job id") != std::string::npos;
  if (!r.ok()) return fields;
  std::istringstream words(r.out);
  std::string w;
  while (words >> w)
    if (const auto eq = w.find('='); eq != std::string::npos) fields[w.substr(0, eq)] = w.substr(eq + 1);
  return fields;
}

// Accounting, where the cluster keeps it (sacct): the final state of a job slurmctld has
// forgotten. Empty where there is no accounting: then what the run left decides.
std::map<std::string, std::string> sacct_job(const std::string& id) {
  std::map<std::string, std::string> fields;
  const CommandResult r = run_command({"sacct", "-n", "-X", "-P", "-j", id, "-o", "JobID,State,ExitCode,NodeList"});
  if (!r.ok()) return fields;
  std::istringstream row(first_line(r.out));
  std::string job_id, state, code, nodes;
  if (!std::getline(row, job_id, '|') || job_id != id || !std::getline(row, state, '|')) return fields;
  std::getline(row, code, '|');
  std::getline(row, nodes, '|');
  fields["JobState"] = state.substr(0, state.find(' '));  // "CANCELLED by 0"
  fields["Reason"] = "from accounting";
  fields["ExitCode"] = code;
  fields["NodeList"] = nodes;
  return fields;
}

}  // namespace

// One poller for every job followed: `squeue -j ID,ID,...` once per interval, so a sweep of many
// jobs costs the controller one query per interval, not one per job.
class SlurmExecutor::Queue {
 public:
  struct State {
    bool fresh = false;  // from a poll that answered after the call
    bool known = false;  // listed by squeue
    std::string state, reason, name;
  };

  explicit Queue(std::chrono::milliseconds interval) : interval_(interval), thread_([this] { loop(); }) {}
  ~Queue() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  void follow(const std::string& id) {
    std::lock_guard lock(mutex_);
    ++followers_[id];
  }
  void forget(const std::string& id) {
    std::lock_guard lock(mutex_);
    if (--followers_[id] <= 0) {
      followers_.erase(id);
      states_.erase(id);
    }
  }
  // The job's state as the next poll after this call sees it (not fresh if none answers soon).
  // Fresh only from a poll that started after this call, so a job followed since a moment ago
  // is never taken for one squeue does not list.
  State next(const std::string& id) {
    std::unique_lock lock(mutex_);
    const std::uint64_t need = starts_ + 1;
    polled_.wait_for(lock, interval_ * 3 + std::chrono::seconds(30), [&] { return stop_ || answered_ >= need; });
    State s;
    if (answered_ >= need)
      if (auto it = states_.find(id); it != states_.end()) s = it->second;
    s.fresh = answered_ >= need;
    return s;
  }

 private:
  void loop() {
    std::unique_lock lock(mutex_);
    while (!stop_) {
      std::string ids;
      for (const auto& [id, n] : followers_) ids += (ids.empty() ? "" : ",") + id;
      if (!ids.empty()) {
        const std::uint64_t this_poll = ++starts_;
        lock.unlock();
        const CommandResult r = run_command({"squeue", "-h", "-t", "all", "-j", ids, "-o", "%i|%T|%j|%r"});
        lock.lock();
        // Only unknown ids: squeue exits 1 with "Invalid job id specified".
        const bool none_known = r.exit_code == 1 && r.err.find("Invalid job id") != std::string::npos;
        if (r.ok() || none_known) {
          for (auto& [id, s] : states_) s.known = false;
          std::istringstream lines(r.out);
          std::string line;
          while (std::getline(lines, line)) {
            const auto a = line.find('|'), b = line.find('|', a + 1), c = line.find('|', b + 1);
            if (a == std::string::npos || b == std::string::npos || c == std::string::npos) continue;
            State& s = states_[line.substr(0, a)];
            s.known = true;
            s.state = line.substr(a + 1, b - a - 1);
            s.name = line.substr(b + 1, c - b - 1);
            s.reason = line.substr(c + 1);
          }
          for (const auto& [id, n] : followers_) states_.try_emplace(id);
          answered_ = this_poll;
          polled_.notify_all();
          failing_ = false;
        } else if (!failing_) {
          failing_ = true;  // logged once per outage
          log_event("slurm", {{"squeue_failed", first_line(r.err.empty() ? r.out : r.err)}, {"exit", r.exit_code}});
        }
      }
      wake_.wait_for(lock, interval_, [&] { return stop_; });
    }
    polled_.notify_all();
  }

  std::chrono::milliseconds interval_;
  std::mutex mutex_;
  std::condition_variable wake_, polled_;
  std::map<std::string, int> followers_;
  std::map<std::string, State> states_;
  std::uint64_t starts_ = 0, answered_ = 0;  // polls started; the start number of the last that answered
  bool stop_ = false, failing_ = false;
  std::thread thread_;
};

SlurmExecutor::SlurmExecutor(SlurmConfig config)
    : config_(std::move(config)), queue_(std::make_unique<Queue>(config_.poll_interval)) {}

SlurmExecutor::~SlurmExecutor() = default;

long SlurmExecutor::time_limit_minutes(const JobRecord& job) const {
  const SpecPlan plan = plan_spec(parse_spec_document(job.spec));
  double seconds = 60 + plan.max_particle_steps * config_.seconds_per_particle_step / std::max(1, config_.cpus_per_task);
  seconds = std::min(seconds, config_.max_run_seconds);
  return std::max(1L, static_cast<long>(std::ceil(seconds / 60)));
}

RunEnd SlurmExecutor::run(const JobRecord& job, const fs::path& partial, const RunHooks& hooks) {
  std::string id;  // once Slurm has the job
  try {
    return submit_and_follow(job, partial, hooks, id);
  } catch (...) {  // a folder that cannot be written, a store that cannot save the reference, ...
    RunEnd end;
    end.error = describe_run_failure(std::current_exception(), config_.data_dir);
    if (!id.empty()) run_command({"scancel", id});  // never leave a run nobody follows
    std::error_code ec;
    fs::remove_all(partial, ec);
    return end;
  }
}

RunEnd SlurmExecutor::submit_and_follow(const JobRecord& job, const fs::path& partial, const RunHooks& hooks,
                                        std::string& id) {
  RunEnd end;
  std::error_code ec;
  fs::remove_all(partial, ec);
  fs::create_directories(partial);
  write_file_atomically(partial / ".spec.json", job.spec);
  const std::string threads = std::to_string(config_.cpus_per_task);
  write_file_atomically(partial / ".batch.sh",
                        "#!/bin/sh\n"
                        "# recoat job " + job.id + ", written by recoat-server's Slurm executor\n"
                        "export OMP_NUM_THREADS=" + threads + "\n"
                        "exec " + quoted(config_.recoat.string()) + " run " + quoted((partial / ".spec.json").string()) +
                        " -o " + quoted(partial.string()) + " --threads " + threads + " --progress-file " +
                        quoted((partial / ".progress.json").string()) + " --outcome " +
                        quoted((partial / ".outcome.json").string()) + " --settled-beds " +
                        quoted((config_.data_dir / "settled-beds").string()) +
                        (config_.checkpoint_seconds > 0 ? " --checkpoint " + quoted(checkpoint_of(partial).string()) +
                                                              " --checkpoint-seconds " + short_number(config_.checkpoint_seconds)
                                                        : std::string()) +
                        "\n");
  const long minutes = time_limit_minutes(job);
  // Submitted held, released once its id is stored: a server that dies in between leaves a held
  // job that never runs, not a run that nobody follows.
  std::vector<std::string> argv = {"sbatch", "--parsable", "--hold", "--job-name=recoat-" + job.id,
                                   "--output=" + (partial / ".slurm.log").string(), "--chdir=" + partial.string(),
                                   "--time=" + std::to_string(minutes), "--ntasks=1", "--cpus-per-task=" + threads,
                                   "--no-requeue"};
  if (!config_.partition.empty()) argv.push_back("--partition=" + config_.partition);
  if (!config_.account.empty()) argv.push_back("--account=" + config_.account);
  argv.insert(argv.end(), config_.extra.begin(), config_.extra.end());
  argv.push_back((partial / ".batch.sh").string());
  const CommandResult r = run_command(argv, std::chrono::seconds(60));
  const std::string given = r.out.substr(0, r.out.find_first_of(";\n"));
  if (!r.ok() || given.empty() || !std::all_of(given.begin(), given.end(), ::isdigit)) {
    fs::remove_all(partial, ec);
    end.error = "Slurm did not accept the job: sbatch " +
                (r.timed_out ? std::string("did not answer within 60 s") : first_line(r.err.empty() ? r.out : r.err));
    return end;
  }
  id = given;
  log_event("slurm", {{"job", job.id}, {"submitted", id}, {"time_minutes", minutes}});
  hooks.submitted(kRefPrefix + id);
  const CommandResult release = run_command({"scontrol", "release", id});
  if (!release.ok()) {
    run_command({"scancel", id});
    fs::remove_all(partial, ec);
    end.error = "Slurm took the job but would not release it: scontrol release " + id + ": " +
                first_line(release.err.empty() ? release.out : release.err);
    return end;
  }
  return follow(id, job, partial, hooks);
}

RunEnd SlurmExecutor::reattach(const JobRecord& job, const fs::path& partial, const RunHooks& hooks) {
  const std::string id = job.executor_ref.substr(std::string(kRefPrefix).size());
  log_event("slurm", {{"job", job.id}, {"reattached", id}});
  try {
    // A job held by a server that died before releasing it is released now.
    if (const auto f = show_job(id); f.count("Reason") && f.at("Reason") == "JobHeldUser") run_command({"scontrol", "release", id});
    return follow(id, job, partial, hooks);
  } catch (...) {
    RunEnd end;
    end.error = describe_run_failure(std::current_exception(), config_.data_dir);
    return end;
  }
}

RunEnd SlurmExecutor::follow(const std::string& id, const JobRecord& job, const fs::path& partial,
                             const RunHooks& hooks) {
  queue_->follow(id);
  struct Forget {
    Queue& q;
    const std::string& id;
    ~Forget() { q.forget(id); }
  } forget{*queue_, id};
  bool started = job.state == JobState::running;
  double progress = job.progress;
  for (;;) {
    if (!hooks.keep_going()) {
      if (hooks.interrupted()) return {RunEnd::detached};
      return cancel(id, partial);
    }
    Queue::State s = queue_->next(id);
    if (!s.fresh) {
      hooks.progress(progress, "slurm: the controller does not answer (squeue)");
      continue;
    }
    // The same id under another name is not our job (ids restart after a cold slurmctld start).
    if (s.known && s.name != "recoat-" + job.id) s.known = false;
    if (!s.known) {  // gone from squeue: one more look, accounting, then what the run left behind
      bool unknown = false;
      auto fields = show_job(id, &unknown);
      if (!fields.empty() && fields.count("JobName") && fields.at("JobName") != "recoat-" + job.id) {
        fields.clear();
        unknown = true;
      }
      if (fields.empty() && !unknown) {  // scontrol failed (a busy controller): ask again later
        hooks.progress(progress, "slurm: the controller does not answer (scontrol)");
        continue;
      }
      if (fields.empty()) fields = sacct_job(id);
      if (fields.empty()) {
        if (!started && fs::exists(partial / ".outcome.json")) hooks.started();  // it ran unseen
        return result_or_lost(id, job, partial);
      }
      s.state = fields.count("JobState") ? fields.at("JobState") : "";
      s.reason = fields.count("Reason") ? fields.at("Reason") : "";
    }
    if (is_running(s.state)) {
      if (!started) hooks.started();
      started = true;
      if (const auto p = read_json(partial / ".progress.json"); p && p->contains("overall")) {
        progress = p->value("overall", 0.0);
        hooks.progress(progress, p->value("stage", std::string()));
      }
    } else if (is_finished(s.state)) {
      // Ended between two polls, or while no server followed: it ran (if it left anything).
      if (!started && fs::exists(partial / ".outcome.json")) hooks.started();
      return finish(id, s.state, s.reason, job, partial);
    } else {
      hooks.progress(0, "slurm: " + s.state + " (" + s.reason + ")");
    }
  }
}

RunEnd SlurmExecutor::result_or_lost(const std::string& id, const JobRecord& job, const fs::path& partial) {
  const auto outcome = read_json(partial / ".outcome.json");
  if (outcome && outcome->value("status", "") == "succeeded") return finish(id, "COMPLETED", "None", job, partial);
  if (outcome && outcome->value("status", "") == "failed") return finish(id, "FAILED", "NonZeroExitCode", job, partial);
  log_event("slurm", {{"job", job.id}, {"lost", id}});
  std::error_code ec;
  fs::remove_all(partial, ec);
  return {RunEnd::lost};
}

RunEnd SlurmExecutor::finish(const std::string& id, const std::string& state, const std::string& reason,
                             const JobRecord& job, const fs::path& partial) {
  RunEnd end;
  const auto outcome = read_json(partial / ".outcome.json");
  const std::string status = outcome ? outcome->value("status", "") : "";
  const std::string slurm_job = "Slurm job " + id;
  if (state == "COMPLETED" && status == "succeeded") {
    const fs::path metrics = partial / outcome->value("metrics_file", "metrics.json");
    if (const auto m = read_json(metrics)) {
      end.kind = RunEnd::succeeded;
      end.metrics = m->dump();
      end.summary = outcome->value("summary", "");
      end.wall_time = outcome->value("wall_time", 0.0);
      std::error_code ec;
      for (const char* f : {".progress.json", ".outcome.json", ".spec.json"}) fs::remove(partial / f, ec);
      return end;
    }
    end.error = slurm_job + " completed, but its metrics file is missing";
  } else if (status == "failed") {
    end.error = outcome->value("error", std::string("the run failed"));  // the words the local executor uses
  } else if (state == "TIMEOUT") {
    const auto fields = show_job(id);
    const std::string limit = fields.count("TimeLimit") ? fields.at("TimeLimit") : "its --time";
    end.error = slurm_job + " was stopped by Slurm at its time limit (TIMEOUT, TimeLimit=" + limit +
                ": --time is the plan's bound of the work, at most --max-run-seconds)";
  } else if (state == "NODE_FAIL" || state == "PREEMPTED" || state == "BOOT_FAIL") {
    // The cluster took the run away, not the run's own doing: run it again (under max_attempts),
    // and it continues from its checkpoint, which lies outside the partial folder.
    const auto fields = show_job(id);
    const std::string node = fields.count("NodeList") ? fields.at("NodeList") : "its node";
    end.kind = RunEnd::lost;
    end.error = state == "PREEMPTED" ? slurm_job + " was preempted by Slurm (PREEMPTED, " + node + ")"
                                     : slurm_job + " lost the node it ran on (" + state + ", " + node +
                                           ", Reason=" + reason + ")";
  } else if (state == "OUT_OF_MEMORY") {
    end.error = slurm_job + " ran out of memory (OUT_OF_MEMORY): ask for more with --slurm-extra --mem=...";
  } else if (state == "CANCELLED") {
    end.error = slurm_job + " was cancelled in Slurm, not through this server (CANCELLED, Reason=" + reason + ")";
  } else {
    const auto fields = show_job(id);
    const std::string code = fields.count("ExitCode") ? fields.at("ExitCode") : "unknown";
    end.error = slurm_job + " ended " + state + " (Reason=" + reason + ", exit code " + code +
                ") before recoat reported a result: the batch script could not start or the run crashed; "
                "its log is jobs/" + job.id + ".slurm.log on the server";
  }
  keep_log_and_remove(job, partial);
  return end;
}

RunEnd SlurmExecutor::cancel(const std::string& id, const fs::path& partial) {
  const CommandResult r = run_command({"scancel", id});
  log_event("slurm", {{"scancel", id}, {"exit", r.exit_code}});
  // Wait until the job has stopped writing before its files go (scancel only asks).
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < give_up) {
    const Queue::State s = queue_->next(id);
    if (s.fresh && (!s.known || is_finished(s.state))) break;
  }
  std::error_code ec;
  fs::remove_all(partial, ec);
  return {RunEnd::stopped};
}

void SlurmExecutor::keep_log_and_remove(const JobRecord& job, const fs::path& partial) const {
  std::error_code ec;
  fs::rename(partial / ".slurm.log", config_.data_dir / "jobs" / (job.id + ".slurm.log"), ec);
  fs::remove_all(partial, ec);
}

}  // namespace recoat::server
