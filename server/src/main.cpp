// recoat-server: the recoating job service. See --help, and README "Job service".
#include <pthread.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "http_api.hpp"
#include "job_service.hpp"
#include "log.hpp"
#include "recoat/atomic_file.hpp"
#include "slurm_executor.hpp"

using namespace recoat::server;

namespace {

const char* kUsage =
    "usage: recoat-server [options]\n"
    "  --host ADDR              address to bind (default 127.0.0.1: this machine only)\n"
    "  --port N                 TCP port, 0 for any free one (default 8080)\n"
    "  --port-file FILE         write the bound port to FILE once listening\n"
    "  --data DIR               job database and results (default ./recoat-data)\n"
    "  --executor local|slurm   what runs the jobs: this server's worker threads (default), or\n"
    "                           Slurm, one batch job of `recoat run` per job (README: Slurm)\n"
    "  --workers N              jobs run at once (local, default 1), or handed to Slurm at once\n"
    "                           (slurm, default 32: Slurm queues them for its CPUs)\n"
    "  --job-threads N          engine threads per job (default: cores / workers; slurm: 1)\n"
    "  --slurm-partition P      sbatch --partition (default: the cluster's default)\n"
    "  --slurm-account A        sbatch --account\n"
    "  --slurm-cpus-per-task N  CPUs per job, also its engine threads (default: --job-threads)\n"
    "  --slurm-extra 'OPTS'     more sbatch options, split at spaces (e.g. '--mem=4G --qos=long')\n"
    "  --slurm-poll-seconds S   how often one squeue follows every job (default 1)\n"
    "  --recoat PATH            the runner Slurm jobs start, at a path the compute nodes see\n"
    "                           (default: recoat beside recoat-server, else ../runner/recoat)\n"
    "  --max-queue N            queued jobs before submissions get 503 (default 64)\n"
    "  --max-particles N        largest job accepted (default 100000)\n"
    "  --max-simulated-time S   longest simulated time accepted [s] (default 5)\n"
    "  --max-particle-steps N   largest planned work, particles x steps (default 1e11)\n"
    "  --max-run-seconds S      wall-clock limit of one run [s] (default 21600)\n"
    "  --checkpoint-seconds S   a running recoating job keeps a checkpoint every S s of wall clock\n"
    "                           and when the server stops; re-queued, it continues from there\n"
    "                           (default 600; 0: none)\n"
    "  --max-body-bytes N       largest request body (default 1048576)\n"
    "  --max-connections N      connections served at once, each on its own thread (default 256)\n"
    "  --request-timeout S      a request's line, headers and body arrive within S s (default 10)\n"
    "  --max-attempts N         runs of a job cut short by restarts before it fails (default 3)\n"
    "  --max-cache-mb N         settled-bed cache DATA/settled-beds, least recently used beds\n"
    "                           evicted beyond N MiB (default 1024)\n"
    "  --token TOKEN            require 'Authorization: Bearer TOKEN' (or env RECOAT_TOKEN)\n"
    "With more engine threads than cores in total, set OMP_WAIT_POLICY=PASSIVE.\n";

struct BadOption : std::runtime_error {
  using std::runtime_error::runtime_error;
};

long long integer(const std::string& flag, const std::string& v, long long lo, long long hi) {
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || x < lo || x > hi)
    throw BadOption(flag + " = '" + v + "': an integer " + std::to_string(lo) + ".." + std::to_string(hi));
  return x;
}

double real(const std::string& flag, const std::string& v, double lo, double hi) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !(x > lo) || !(x <= hi))
    throw BadOption(flag + " = '" + v + "': a number in (" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

std::vector<std::string> split_at_spaces(const std::string& s) {
  std::vector<std::string> words;
  std::istringstream in(s);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// The runner a Slurm job starts: given, or the one installed or built beside this server.
std::filesystem::path find_recoat(const std::string& given) {
  namespace fs = std::filesystem;
  if (!given.empty()) {
    if (!fs::is_regular_file(given)) throw BadOption("--recoat = '" + given + "': no such file");
    return fs::absolute(given);
  }
  const fs::path self = fs::read_symlink("/proc/self/exe").parent_path();
  for (const fs::path& p : {self / "recoat", self.parent_path() / "runner" / "recoat"})
    if (fs::is_regular_file(p)) return p;
  throw BadOption("--executor slurm: no recoat beside " + self.string() + " nor in ../runner; name it with --recoat");
}

}  // namespace

int main(int argc, char** argv) {
  ServiceConfig service;
  HttpConfig http;
  std::string port_file, executor = "local", recoat_path;
  SlurmConfig slurm;
  bool workers_given = false, cpus_given = false;
  if (const char* t = std::getenv("RECOAT_TOKEN")) http.token = t;
  try {
    for (int a = 1; a < argc; ++a) {
      const std::string k = argv[a];
      if (k == "-h" || k == "--help") {
        std::fputs(kUsage, stdout);
        return 0;
      }
      if (a + 1 >= argc) throw BadOption(k + ": unknown option or missing value");
      const std::string v = argv[++a];
      if (k == "--host") http.host = v;
      else if (k == "--port") http.port = static_cast<int>(integer(k, v, 0, 65535));
      else if (k == "--port-file") port_file = v;
      else if (k == "--data") service.data_dir = v;
      else if (k == "--workers") service.workers = static_cast<int>(integer(k, v, 1, 256)), workers_given = true;
      else if (k == "--executor") {
        if (v != "local" && v != "slurm") throw BadOption("--executor = '" + v + "': local or slurm");
        executor = v;
      } else if (k == "--slurm-partition") slurm.partition = v;
      else if (k == "--slurm-account") slurm.account = v;
      else if (k == "--slurm-cpus-per-task")
        slurm.cpus_per_task = static_cast<int>(integer(k, v, 1, 1024)), cpus_given = true;
      else if (k == "--slurm-extra") {
        for (auto& w : split_at_spaces(v)) slurm.extra.push_back(w);
      } else if (k == "--slurm-poll-seconds")
        slurm.poll_interval = std::chrono::milliseconds(std::llround(1000 * real(k, v, 0.01, 3600)));
      else if (k == "--recoat") recoat_path = v;
      else if (k == "--job-threads") service.job_threads = static_cast<int>(integer(k, v, 1, 1024));
      else if (k == "--max-queue") service.max_queue = static_cast<std::size_t>(integer(k, v, 1, 1000000));
      else if (k == "--max-particles") service.max_particles = static_cast<std::size_t>(integer(k, v, 1, 100000000));
      else if (k == "--max-simulated-time") service.max_simulated_time = real(k, v, 0, 1e6);
      else if (k == "--max-particle-steps") service.max_particle_steps = real(k, v, 0, 1e18);
      else if (k == "--max-run-seconds") service.max_run_seconds = real(k, v, 0, 1e7);
      else if (k == "--checkpoint-seconds") service.checkpoint_seconds = real(k, v, 0, 1e7);
      else if (k == "--max-connections") http.connections.max_connections = static_cast<int>(integer(k, v, 1, 10000));
      else if (k == "--request-timeout")
        http.connections.request_timeout = std::chrono::milliseconds(std::llround(1000 * real(k, v, 0, 3600)));
      else if (k == "--max-body-bytes") http.max_body_bytes = static_cast<std::size_t>(integer(k, v, 1024, 1LL << 30));
      else if (k == "--max-attempts") service.max_attempts = static_cast<int>(integer(k, v, 1, 100));
      else if (k == "--max-cache-mb")
        service.settled_beds_max_bytes = static_cast<std::uintmax_t>(integer(k, v, 1, 1LL << 24)) << 20;
      else if (k == "--token") http.token = v;
      else throw BadOption(k + ": unknown option");
    }
    if (executor == "slurm") {
      slurm.recoat = find_recoat(recoat_path);
      if (!workers_given) service.workers = 32;
      if (!cpus_given) slurm.cpus_per_task = service.job_threads > 0 ? service.job_threads : 1;
      service.job_threads = slurm.cpus_per_task;
      slurm.data_dir = std::filesystem::absolute(service.data_dir);
      slurm.max_run_seconds = service.max_run_seconds;
      slurm.checkpoint_seconds = service.checkpoint_seconds;
    }
  } catch (const BadOption& e) {
    std::fprintf(stderr, "recoat-server: %s\n%s", e.what(), kUsage);
    return 2;
  }

  // SIGINT/SIGTERM are taken by one thread (sigwait), which stops the server in order: no new
  // requests, running jobs back to the queue, the database closed.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  try {
    std::unique_ptr<Executor> runs;  // none: the local executor
    if (executor == "slurm") runs = std::make_unique<SlurmExecutor>(slurm);
    JobService jobs(service, std::move(runs));
    HttpApi api(jobs, http);
    const int port = api.bind();
    if (!port_file.empty()) {
      recoat::write_file_atomically(port_file, std::to_string(port) + "\n");
    }
    log_event("listening", {{"url", "http://" + http.host + ":" + std::to_string(port)},
                            {"data", service.data_dir.string()},
                            {"executor", jobs.executor_name()},
                            {"workers", jobs.config().workers},
                            {"job_threads", jobs.config().job_threads},
                            {"auth", !http.token.empty()}});
    std::thread stopper([&] {
      int sig = 0;
      sigwait(&stop_signals, &sig);
      log_event("stopping", {{"signal", sig}});
      api.stop();
    });
    api.serve();
    jobs.stop();
    pthread_kill(stopper.native_handle(), SIGTERM);  // if serve() ended for another reason
    stopper.join();
    log_event("stopped");
    return 0;
  } catch (const std::exception& e) {
    log_event("fatal", {{"what", e.what()}});
    return 1;
  }
}
