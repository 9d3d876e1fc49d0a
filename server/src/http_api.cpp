#include "http_api.hpp"

#include <httplib.h>

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <regex>

#include "connections.hpp"
#include "embedded_files.hpp"
#include "log.hpp"

namespace recoat::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kJson = "application/json";
constexpr std::size_t kMaxHeaders = 100;  // header fields in one request

json job_json(const JobRecord& j) {
  auto or_null = [](const std::string& s) { return s.empty() ? json(nullptr) : json(s); };
  const std::string self = "/v1/jobs/" + j.id;
  json out = {{"id", j.id},
              {"state", to_string(j.state)},
              {"kind", j.kind},
              {"name", j.name},
              {"progress", j.progress},
              {"stage", j.stage},
              {"created", j.created},
              {"started", or_null(j.started)},
              {"finished", or_null(j.finished)},
              {"error", or_null(j.error)},
              {"spec_hash", j.spec_hash},
              {"attempts", j.attempts},
              {"particles", j.particles},
              {"links", {{"self", self}, {"metrics", self + "/metrics"}, {"files", self + "/files"}}}};
  if (j.executor_ref.rfind("slurm:", 0) == 0) out["slurm_job_id"] = j.executor_ref.substr(6);
  if (j.state == JobState::succeeded) {
    out["wall_time"] = j.wall_time;
    out["summary"] = j.summary;
    // What the run warned about (a settle at its time limit, a dose beyond the reservoir, lost
    // powder) is in its metrics; the job says it too, so that nobody has to open them to see it.
    const json m = json::parse(j.metrics, nullptr, false);
    json warnings = json::array();
    if (m.is_object() && m.contains("warnings") && m["warnings"].is_array())
      for (const auto& w : m["warnings"])
        if (w.is_string()) warnings.push_back(w);
    out["warnings"] = warnings;
  }
  return out;
}

// Text that came from a request (a page token, a name) may hold invalid UTF-8: replaced, never
// thrown at the client as a 500.
std::string dump(const json& j) { return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n"; }

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(dump(body), kJson);
}

// RFC 9457 problem details, with our list of field errors.
void send_problem(httplib::Response& res, const httplib::Request& req, int status, const std::string& slug,
                  const std::string& title, const std::string& detail, const std::vector<FieldError>& fields = {}) {
  json p = {{"type", slug.empty() ? "about:blank" : "urn:recoat:problem:" + slug},
            {"title", title},
            {"status", status},
            {"detail", detail},
            {"instance", req.path}};
  if (!fields.empty()) {
    // A spec of 60,000 unknown keys must not buy a 30 MB answer: the first kMaxListed are listed.
    constexpr std::size_t kMaxListed = 50;
    json list = json::array();
    for (std::size_t i = 0; i < fields.size() && i < kMaxListed; ++i)
      list.push_back({{"field", fields[i].field}, {"value", fields[i].value}, {"allowed", fields[i].allowed}});
    p["errors"] = list;
    if (fields.size() > kMaxListed) p["errors_not_listed"] = fields.size() - kMaxListed;
  }
  res.status = status;
  res.set_content(dump(p), "application/problem+json");
}

void send_error(httplib::Response& res, const httplib::Request& req, const ServiceError& e) {
  static const std::map<ServiceError::Kind, std::pair<int, const char*>> map = {
      {ServiceError::bad_request, {400, "bad-request"}}, {ServiceError::invalid_spec, {422, "invalid-spec"}},
      {ServiceError::conflict, {409, "conflict"}},       {ServiceError::queue_full, {503, "queue-full"}},
      {ServiceError::not_found, {404, "not-found"}},     {ServiceError::not_ready, {409, "not-ready"}}};
  const auto [status, slug] = map.at(e.kind);
  if (e.kind == ServiceError::queue_full) res.set_header("Retry-After", "5");
  send_problem(res, req, status, slug, e.title, e.what(), e.fields);
}

const char* mime_type(const std::string& name) {
  const std::string ext = fs::path(name).extension().string();
  if (ext == ".json") return kJson;
  if (ext == ".h5") return "application/x-hdf5";
  if (ext == ".xmf") return "application/xml";
  if (ext == ".csv") return "text/csv";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

// A served name is one plain file name that the job's manifest lists: no separators, no "..",
// nothing hidden. Anything else never reaches the file system.
bool plain_file_name(const std::string& name) {
  static const std::regex ok("[A-Za-z0-9][A-Za-z0-9._-]{0,127}");
  return std::regex_match(name, ok) && name.find("..") == std::string::npos;
}

}  // namespace

HttpApi::HttpApi(JobService& service, HttpConfig config)
    : service_(service), config_(std::move(config)), http_(std::make_unique<BoundedServer>(config_.connections)) {
  routes();
}

HttpApi::~HttpApi() = default;

int HttpApi::bind() {
  const int port = config_.port == 0 ? http_->bind_to_any_port(config_.host)
                                     : (http_->bind_to_port(config_.host, config_.port) ? config_.port : -1);
  if (port <= 0)
    throw std::runtime_error("cannot listen on " + config_.host + ":" + std::to_string(config_.port) +
                             " (in use, or not an address of this machine)");
  return port;
}

void HttpApi::serve() { http_->serve(); }
void HttpApi::stop() { http_->stop_serving(); }

// The methods each route answers, for 405 and its Allow header: from the routes themselves.
std::string HttpApi::allowed_methods(const std::string& path) const {
  std::string methods;
  for (const char* m : {"GET", "POST", "DELETE"})  // in this order, whatever the registration order
    for (const auto& [pattern, method] : route_methods_)
      if (method == m && std::regex_match(path, pattern)) {
        methods += (methods.empty() ? "" : ", ") + method;
        break;
      }
  return methods;
}

void HttpApi::routes() {
  httplib::Server& s = *http_;
  s.set_payload_max_length(config_.max_body_bytes);
  // Every route is registered here and only here, with its method.
  auto add = [&](const std::string& method, const std::string& pattern, httplib::Server::Handler handler) {
    route_methods_.emplace_back(std::regex(pattern), method);
    if (method == "GET") s.Get(pattern, std::move(handler));
    else if (method == "POST") s.Post(pattern, std::move(handler));
    else if (method == "DELETE") s.Delete(pattern, std::move(handler));
  };
  s.set_logger([](const httplib::Request& req, const httplib::Response& res) {
    log_event("request", {{"method", req.method},
                          {"path", req.path},
                          {"status", res.status},
                          {"remote", req.remote_addr},
                          {"bytes", res.body.size()}});
  });
  s.set_error_handler(httplib::Server::HandlerWithResponse([this](const httplib::Request& req, httplib::Response& res) {
    if (res.status == 400 || res.status == 408 || res.status == 413 || res.status == 414 || res.status == 431) {
      res.set_header("Connection", "close");  // after a malformed request, the next one's start is unknown
      close_after_this_request();
    }
    if (!res.body.empty() || res.content_length_ > 0) return httplib::Server::HandlerResponse::Unhandled;
    if (res.status == 400 && request_timed_out())
      send_problem(res, req, 408, "request-timeout", "Request timeout",
                   "the request's line, headers and body did not arrive within " +
                       std::to_string(config_.connections.request_timeout.count()) + " ms (--request-timeout)");
    else if (res.status == 413)
      send_problem(res, req, 413, "too-large", "Request body too large",
                   "the body exceeds " + std::to_string(config_.max_body_bytes) + " bytes (--max-body-bytes)");
    else if (res.status == 404)
      send_problem(res, req, 404, "not-found", "Not found", "no route or resource " + req.method + " " + req.path);
    else if (res.status == 400)
      send_problem(res, req, 400, "bad-request", "Unreadable request",
                   "the request could not be read: a malformed request line, header or chunked body, or a "
                   "header line longer than 8192 bytes");
    else
      send_problem(res, req, res.status, "", "HTTP error " + std::to_string(res.status), "");
    return httplib::Server::HandlerResponse::Handled;
  }));
  s.set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    // The library's words stay in the log; the client gets an id to quote.
    static std::atomic<std::uint64_t> next_error{1};
    const std::string id = "e" + std::to_string(next_error++) + "-" + std::to_string(::getpid());
    log_event("error", {{"path", req.path}, {"method", req.method}, {"error_id", id}, {"what", what}});
    send_problem(res, req, 500, "internal", "Internal server error",
                 "an unexpected error; the server's log has it under error_id " + id);
  });
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    // Refusals before any body is read (or waited for); the connection then closes, so that an
    // unread body is never taken for the next request.
    auto refuse = [&](int status, const char* slug, const char* title, const std::string& detail,
                      std::vector<FieldError> fields = {}) {
      res.set_header("Connection", "close");
      close_after_this_request();
      send_problem(res, req, status, slug, title, detail, fields);
      return httplib::Server::HandlerResponse::Handled;
    };
    if (req.headers.size() > kMaxHeaders)
      return refuse(431, "too-many-headers", "Request header fields too large",
                    std::to_string(req.headers.size()) + " header fields; at most " + std::to_string(kMaxHeaders));
    const auto lengths = req.get_header_value_count("Content-Length");
    if (lengths > 1 || (lengths == 1 && req.has_header("Transfer-Encoding")))
      return refuse(400, "bad-request", "Ambiguous body length",
                    "a request has one Content-Length or Transfer-Encoding: chunked, not both or two");
    // A method the route does not answer gets 405.
    const std::string allowed = allowed_methods(req.path);  // from the routes registered below
    const std::string methods = ", " + allowed + (allowed.find("GET") != std::string::npos ? ", HEAD," : ",");
    if (!allowed.empty() && methods.find(", " + req.method + ",") == std::string::npos) {
      res.set_header("Allow", allowed);
      return refuse(405, "", "Method not allowed", req.method + " " + req.path + "; allowed: " + allowed);
    }
    // A spec is JSON; a form or an upload sent here by mistake is named as such.
    const std::string type = req.get_header_value("Content-Type");
    if (req.method == "POST" && !type.empty() && type.substr(0, type.find(';')) != kJson)
      return refuse(415, "unsupported-media-type", "Unsupported media type", "a spec is sent as application/json",
                    {{"Content-Type", type, "application/json"}});
    if (config_.token.empty() || req.path == "/v1/health") return httplib::Server::HandlerResponse::Unhandled;
    const std::string expected = "Bearer " + config_.token, got = req.get_header_value("Authorization");
    unsigned diff = got.size() != expected.size();  // compared in full, whatever the first difference
    for (std::size_t i = 0; i < got.size() && i < expected.size(); ++i) diff |= got[i] ^ expected[i];
    if (diff == 0) return httplib::Server::HandlerResponse::Unhandled;
    res.set_header("WWW-Authenticate", "Bearer");
    send_problem(res, req, 401, "unauthorized", "Missing or wrong bearer token",
                 "send the header Authorization: Bearer <token>");
    return httplib::Server::HandlerResponse::Handled;
  });

  // Every handler turns ServiceError into its problem response.
  auto guarded = [](auto handler) {
    return [handler](const httplib::Request& req, httplib::Response& res) {
      try {
        handler(req, res);
      } catch (const ServiceError& e) {
        send_error(res, req, e);
      }
    };
  };
  auto job_or_404 = [this](const std::string& id) {
    auto job = service_.get(id);
    if (!job) throw ServiceError(ServiceError::not_found, "No such job", "job " + id + " does not exist");
    return *job;
  };

  add("GET", "/v1/health", [this](const httplib::Request&, httplib::Response& res) {
    const auto c = service_.counts();
    const ServiceConfig& k = service_.config();
    send_json(res, 200,
              {{"status", "ok"},
               {"version", RECOAT_VERSION},
               {"queued", c.queued},
               {"running", c.running},
               {"executor", service_.executor_name()},
               {"workers", k.workers},
               {"job_threads", k.job_threads},
               {"limits",
                {{"max_queue", k.max_queue},
                 {"max_particles", k.max_particles},
                 {"max_simulated_time", k.max_simulated_time},
                 {"max_particle_steps", k.max_particle_steps},
                 {"max_run_seconds", k.max_run_seconds},
                 {"max_body_bytes", config_.max_body_bytes},
                 {"max_connections", config_.connections.max_connections},
                 {"request_timeout", config_.connections.request_timeout.count() / 1000.0}}}});
  });
  add("GET", "/v1/openapi.json", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(openapi_document(), kJson);
  });
  add("GET", "/v1/schemas", [](const httplib::Request&, httplib::Response& res) {
    json names = json::array();
    for (const auto& [name, text] : embedded_schemas()) names.push_back({{"name", name}, {"href", "/v1/schemas/" + name}});
    send_json(res, 200, {{"schemas", names}});
  });
  add("GET", R"(/v1/schemas/([^/]+))", guarded([](const httplib::Request& req, httplib::Response& res) {
    const auto& all = embedded_schemas();
    const auto it = all.find(req.matches[1].str());
    if (it == all.end())
      throw ServiceError(ServiceError::not_found, "No such schema", req.matches[1].str() + " is not a schema of this server");
    res.set_content(it->second, "application/schema+json");
  }));

  add("POST", "/v1/jobs", guarded([this](const httplib::Request& req, httplib::Response& res) {
    const auto r = service_.submit(req.body, req.get_header_value("Idempotency-Key"));
    res.set_header("Location", "/v1/jobs/" + r.job.id);
    if (!r.created) res.set_header("Idempotent-Replayed", "true");
    send_json(res, r.created ? 201 : 200, job_json(r.job));
  }));
  add("GET", "/v1/jobs", guarded([this](const httplib::Request& req, httplib::Response& res) {
    const JobPage page =
        service_.list(req.get_param_value("state"), req.get_param_value("limit"), req.get_param_value("page_token"));
    json jobs = json::array();
    for (const auto& j : page.jobs) jobs.push_back(job_json(j));
    send_json(res, 200, {{"jobs", jobs}, {"next_page_token", page.next_page_token.empty() ? json(nullptr) : json(page.next_page_token)}});
  }));
  add("GET", R"(/v1/jobs/([0-9a-f]{16}))", guarded([job_or_404](const httplib::Request& req, httplib::Response& res) {
    send_json(res, 200, job_json(job_or_404(req.matches[1].str())));
  }));
  add("DELETE", R"(/v1/jobs/([0-9a-f]{16}))", guarded([this, job_or_404](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1].str();
    switch (service_.cancel_or_delete(id)) {
      case JobService::Removal::deleted: res.status = 204; break;
      case JobService::Removal::cancelled: send_json(res, 200, job_json(job_or_404(id))); break;
      case JobService::Removal::cancel_requested: send_json(res, 202, job_json(job_or_404(id))); break;
    }
  }));
  auto finished_job = [job_or_404](const std::string& id) {
    const JobRecord job = job_or_404(id);
    if (job.state != JobState::succeeded)
      throw ServiceError(ServiceError::not_ready, "The job has no results",
                         "job " + id + " is " + to_string(job.state) + (job.error.empty() ? "" : ": " + job.error));
    return job;
  };
  add("GET", R"(/v1/jobs/([0-9a-f]{16})/metrics)", guarded([finished_job](const httplib::Request& req, httplib::Response& res) {
    res.set_content(json::parse(finished_job(req.matches[1].str()).metrics).dump(2) + "\n", kJson);
  }));
  // The spec as it was submitted (any state): what a study keeps beside a run's metrics.
  add("GET", R"(/v1/jobs/([0-9a-f]{16})/spec)", guarded([job_or_404](const httplib::Request& req, httplib::Response& res) {
    res.set_content(job_or_404(req.matches[1].str()).spec, kJson);
  }));
  add("GET", R"(/v1/jobs/([0-9a-f]{16})/files)", guarded([finished_job](const httplib::Request& req, httplib::Response& res) {
    const JobRecord job = finished_job(req.matches[1].str());
    json files = json::parse(job.files);
    for (auto& f : files) f["href"] = "/v1/jobs/" + job.id + "/files/" + f["name"].get<std::string>();
    send_json(res, 200, {{"job", job.id}, {"files", files}});
  }));
  add("GET", R"(/v1/jobs/([0-9a-f]{16})/files/(.+))", guarded([this, finished_job](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[2].str();
    if (!plain_file_name(name))
      throw ServiceError(ServiceError::bad_request, "Bad file name", "a file is named by one plain name from the manifest",
                         {{"name", name, "a name listed by GET /v1/jobs/{id}/files"}});
    const JobRecord job = finished_job(req.matches[1].str());
    for (const auto& f : json::parse(job.files)) {
      if (f["name"] != name) continue;
      const fs::path path = service_.job_folder(job.id) / name;
      const std::size_t size = f["size"].get<std::size_t>();
      auto in = std::make_shared<std::ifstream>(path, std::ios::binary);
      if (!*in) throw std::runtime_error("result file missing: " + path.string());
      res.set_header("ETag", "\"" + f["sha256"].get<std::string>() + "\"");
      res.set_header("Accept-Ranges", "bytes");
      res.set_content_provider(size, mime_type(name), [in](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        std::vector<char> buf(std::min<std::size_t>(length, 1 << 16));
        in->seekg(static_cast<std::streamoff>(offset));
        in->read(buf.data(), static_cast<std::streamsize>(buf.size()));
        if (in->gcount() <= 0) return false;
        sink.write(buf.data(), static_cast<std::size_t>(in->gcount()));
        return true;
      });
      return;
    }
    throw ServiceError(ServiceError::not_found, "No such file", name + " is not in job " + job.id + "'s manifest");
  }));
}

}  // namespace recoat::server
