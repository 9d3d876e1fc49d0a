#include "service_client.hpp"

#include <httplib.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "recoat/sha256.hpp"

namespace recoat::client {
using nlohmann::json;

namespace {

// The problem document's fields as "path = value (allowed: ...)" lines.
std::string describe(int status, const std::string& body) {
  const json p = json::parse(body, nullptr, false);
  if (p.is_discarded() || !p.is_object()) return "HTTP " + std::to_string(status) + (body.empty() ? "" : ": " + body);
  std::string s = "HTTP " + std::to_string(status) + ": " + p.value("title", std::string()) + " - " +
                  p.value("detail", std::string());
  if (p.contains("errors"))
    for (const auto& e : p["errors"])
      s += "\n  " + e.value("field", "") + " = " + e.value("value", "") + "  (allowed: " + e.value("allowed", "") + ")";
  return s;
}

[[noreturn]] void fail(const httplib::Result& r, const std::string& server) {
  if (!r) throw ClientError(unreachable, 0, "cannot reach the server at " + server + " (" + httplib::to_string(r.error()) + ")");
  const int s = r->status;
  const int code = s == 404 ? not_found : s == 503 ? queue_full : s >= 500 ? unreachable : s >= 400 ? usage : failure;
  throw ClientError(code, s, describe(s, r->body), json::parse(r->body, nullptr, false));
}

}  // namespace

ServiceClient::ServiceClient(const std::string& server, const std::string& token)
    : http_(std::make_unique<httplib::Client>(server)), server_(server) {
  if (!http_->is_valid()) throw ClientError(usage, 0, "bad server address '" + server + "' (expected http://host:port)");
  http_->set_connection_timeout(5);
  http_->set_read_timeout(60);
  if (!token.empty()) http_->set_bearer_token_auth(token.c_str());
}

ServiceClient::~ServiceClient() = default;

json ServiceClient::get_json(const std::string& path) {
  auto r = http_->Get(path.c_str());
  if (!r || r->status != 200) fail(r, server_);
  return json::parse(r->body);
}

json ServiceClient::submit(const std::string& spec_text, const std::string& key, int retries, bool* created) {
  httplib::Headers h;
  if (!key.empty()) h.emplace("Idempotency-Key", key);
  for (int attempt = 0;; ++attempt) {
    auto r = http_->Post("/v1/jobs", h, spec_text, "application/json");
    if (r && (r->status == 201 || r->status == 200)) {
      if (created) *created = r->status == 201;
      return json::parse(r->body);
    }
    if (r && r->status == 503 && attempt < retries) {
      int wait = 5;
      if (r->has_header("Retry-After")) wait = std::max(1, std::atoi(r->get_header_value("Retry-After").c_str()));
      std::this_thread::sleep_for(std::chrono::seconds(wait));
      continue;
    }
    fail(r, server_);
  }
}

json ServiceClient::job(const std::string& id) { return get_json("/v1/jobs/" + id); }
json ServiceClient::metrics(const std::string& id) { return get_json("/v1/jobs/" + id + "/metrics"); }
json ServiceClient::files(const std::string& id) { return get_json("/v1/jobs/" + id + "/files"); }

json ServiceClient::list(const std::string& state, int limit, const std::string& token) {
  httplib::Params p{{"limit", std::to_string(limit)}};
  if (!state.empty()) p.emplace("state", state);
  if (!token.empty()) p.emplace("page_token", token);
  auto r = http_->Get("/v1/jobs", p, httplib::Headers{});
  if (!r || r->status != 200) fail(r, server_);
  return json::parse(r->body);
}

json ServiceClient::cancel(const std::string& id) {
  auto r = http_->Delete(("/v1/jobs/" + id).c_str());
  if (!r || (r->status != 200 && r->status != 202 && r->status != 204)) fail(r, server_);
  return r->status == 204 ? json(nullptr) : json::parse(r->body);
}

void ServiceClient::download(const std::string& href, const std::filesystem::path& to, const std::string& expected) {
  const auto tmp = to.parent_path() / ("." + to.filename().string() + ".part");
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw ClientError(failure, 0, "cannot write " + tmp.string());
    auto r = http_->Get(href.c_str(), [&](const char* data, std::size_t n) {
      out.write(data, static_cast<std::streamsize>(n));
      return static_cast<bool>(out);
    });
    if (!r || r->status != 200) {
      out.close();
      std::filesystem::remove(tmp);
      fail(r, server_);
    }
    if (!out) throw ClientError(failure, 0, "cannot write " + tmp.string());
  }
  const std::string sha = sha256_file_hex(tmp);
  if (sha != expected) {
    std::filesystem::remove(tmp);
    throw ClientError(bad_checksum, 200, to.filename().string() + ": SHA-256 " + sha + ", the manifest says " + expected);
  }
  std::filesystem::rename(tmp, to);
}

}  // namespace recoat::client
