// recoat-client: the job service from a shell. HTTP only; no engine code.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "recoat/sha256.hpp"
#include "service_client.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace recoat::client;

namespace {

const char* kUsage =
    "usage: recoat-client [--server URL] [--token TOKEN] [--json] COMMAND ...\n"
    "  submit SPEC.json [--wait] [--key IDEMPOTENCY_KEY]   queue a job, print its id\n"
    "  status ID                                          state, progress, stage; once done its summary and warnings\n"
    "  list [--state S] [--limit N] [--all]               jobs in submission order\n"
    "  wait ID [--timeout S]                              a progress bar until the job ends\n"
    "  metrics ID                                         the metrics document\n"
    "  fetch ID -o DIR                                    download the result files, check SHA-256\n"
    "  cancel ID                                          cancel a queued/running job, delete a finished one\n"
    "  sweep SPEC.json --vary FIELD=v1,v2,... [--vary ...] [-o FILE.csv] [--key-prefix P] [--resume]\n"
    "        submit every combination (FIELD is a JSON path such as contact.surface_energy),\n"
    "        wait, and write one CSV row of metrics per job (stdout without -o). Each job's\n"
    "        idempotency key is its canonical spec's SHA-256 (P + the combination's number with\n"
    "        --key-prefix), so the same sweep run again reuses every job that did not fail;\n"
    "        --resume keeps the succeeded rows of FILE.csv as they are (by spec_sha256, the\n"
    "        canonical spec's hash), so a sweep resumes from its CSV on any server\n"
    "Server from --server or RECOAT_SERVER (default http://127.0.0.1:8080), token from --token or\n"
    "RECOAT_TOKEN. Exit codes: 0 ok, 1 other error, 2 usage or spec refused (4xx), 3 job failed,\n"
    "4 job cancelled, 5 no such job, 6 server unreachable or 5xx, 7 checksum mismatch, 8 queue full.\n";

struct Options {
  std::string server = "http://127.0.0.1:8080", token;
  bool json_out = false;
  std::vector<std::string> args;  // the command and its arguments
};

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ClientError(usage, 0, "cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void print(const Options& o, const json& j, const std::string& text) {
  if (o.json_out) std::printf("%s\n", j.dump(2).c_str());
  else std::fputs(text.c_str(), stdout);
}

std::string status_line(const json& j) {
  std::ostringstream s;
  s << j["id"].get<std::string>() << "  " << j["state"].get<std::string>();
  if (j["state"] == "running") s << "  " << static_cast<int>(100 * j["progress"].get<double>()) << "%  " << j["stage"].get<std::string>();
  if (!j["name"].get<std::string>().empty()) s << "  " << j["name"].get<std::string>();
  if (j["error"].is_string()) s << "  (" << j["error"].get<std::string>() << ")";
  s << "\n";
  return s.str();
}

// A succeeded job's summary and warnings, as `recoat run` prints them.
std::string outcome_text(const json& j) {
  std::string text = j.contains("summary") && j["summary"].is_string() ? j["summary"].get<std::string>() : "";
  if (j.contains("warnings") && j["warnings"].is_array())
    for (const auto& w : j["warnings"])
      if (w.is_string()) text += "warning: " + w.get<std::string>() + "\n";
  return text;
}

int exit_for_state(const std::string& state) {
  return state == "succeeded" ? ok : state == "failed" ? job_failed : state == "cancelled" ? job_cancelled : failure;
}

bool finished(const json& j) {
  const std::string s = j["state"];
  return s == "succeeded" || s == "failed" || s == "cancelled";
}

// Polls until the job ends: a bar on a terminal, a line per stage or 10 % otherwise.
json wait_for(ServiceClient& c, const std::string& id, double timeout, bool quiet) {
  const bool tty = isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  std::string last;
  for (int polls = 0;; ++polls) {
    json j = c.job(id);
    const double p = j["progress"].get<double>();
    const std::string stage = j["stage"].get<std::string>(), state = j["state"].get<std::string>();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!quiet) {
      char line[160];
      if (tty) {
        const int width = 30, filled = static_cast<int>(p * width);
        std::snprintf(line, sizeof line, "\r%s [%-*s] %3.0f%% %-10s %-12s %4.0f s ", id.c_str(), width,
                      std::string(filled, '#').c_str(), 100 * p, state.c_str(), stage.c_str(), elapsed);
        std::fputs(line, stderr);
      } else {
        std::snprintf(line, sizeof line, "%s %s %s %.0f%%\n", id.c_str(), state.c_str(), stage.c_str(),
                      10 * std::floor(10 * p));
        if (line != last) std::fputs(line, stderr);
        last = line;
      }
    }
    if (finished(j)) {
      if (!quiet && tty) std::fputc('\n', stderr);
      return j;
    }
    if (timeout > 0 && elapsed > timeout) throw ClientError(failure, 0, "job " + id + " still " + state + " after " + std::to_string(timeout) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(polls < 10 ? 300 : 1000));
  }
}

// Sets a dotted JSON path ("contact.surface_energy") in doc, creating objects on the way.
void set_path(json& doc, const std::string& path, const json& value) {
  json* node = &doc;
  std::stringstream parts(path);
  std::string key;
  std::vector<std::string> keys;
  while (std::getline(parts, key, '.')) keys.push_back(key);
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    if (!node->contains(keys[i])) (*node)[keys[i]] = json::object();
    node = &(*node)[keys[i]];
    if (!node->is_object()) throw ClientError(usage, 0, "--vary " + path + ": " + keys[i] + " is not an object in the spec");
  }
  (*node)[keys.back()] = value;
}

json parse_value(const std::string& text) {
  const json v = json::parse(text, nullptr, false);
  return v.is_discarded() ? json(text) : v;
}

// Numeric and boolean leaves of the metrics as "a.b" columns (arrays as "a.0.b").
// Lists of the metrics document a CSV keeps as their length: per-particle ones (where each lost
// particle went), not one column per particle and coordinate, and the per-stage timings.
bool is_per_particle_list(const std::string& key) { return key == "lost_particles" || key == "stages"; }

void flatten(const json& j, const std::string& prefix, std::map<std::string, std::string>& out) {
  if (j.is_object() || j.is_array()) {
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
      const std::string key = j.is_object() ? it.key() : std::to_string(i);
      const std::string path = prefix.empty() ? key : prefix + "." + key;
      if (j.is_object() && it->is_array() && is_per_particle_list(key)) out[path + ".count"] = std::to_string(it->size());
      else flatten(*it, path, out);
    }
  } else if (j.is_number() || j.is_boolean()) {
    out[prefix] = j.dump();
  }
}

std::string csv_cell(std::string s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

// A CSV as csv_cell writes it (quoted cells may hold commas, quotes and newlines): rows of cells.
std::vector<std::vector<std::string>> read_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (quoted) {
      if (ch == '"' && i + 1 < text.size() && text[i + 1] == '"') cell += '"', ++i;
      else if (ch == '"') quoted = false;
      else cell += ch;
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      rows.back().push_back(cell), cell.clear();
    } else if (ch == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
      continue;  // a CSV saved with CRLF line ends
    } else if (ch == '\n') {
      rows.back().push_back(cell), cell.clear();
      rows.emplace_back();
    } else {
      cell += ch;
    }
  }
  if (!cell.empty() || !rows.back().empty()) rows.back().push_back(cell);
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// --resume: the succeeded rows of an earlier CSV of this sweep, by their spec's SHA-256.
std::map<std::string, std::map<std::string, std::string>> succeeded_rows(const std::string& path) {
  std::map<std::string, std::map<std::string, std::string>> by_hash;
  std::ifstream in(path, std::ios::binary);
  if (!in) return by_hash;  // nothing to resume from: the first run
  std::ostringstream text;
  text << in.rdbuf();
  const auto rows = read_csv(text.str());
  if (rows.empty()) return by_hash;
  const auto& header = rows[0];
  for (std::size_t r = 1; r < rows.size(); ++r) {
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < rows[r].size(); ++k) row[header[k]] = rows[r][k];
    if (row["state"] == "succeeded" && !row["spec_sha256"].empty()) by_hash[row["spec_sha256"]] = row;
  }
  return by_hash;
}

int cmd_sweep(ServiceClient& c, const Options& o, const std::vector<std::string>& a) {
  std::string spec_path, out, prefix;
  bool resume = false;
  std::vector<std::pair<std::string, std::vector<json>>> vary;
  for (std::size_t i = 1; i < a.size(); ++i) {
    if (a[i] == "--vary" && i + 1 < a.size()) {
      const std::string v = a[++i];
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == v.size())
        throw ClientError(usage, 0, "--vary " + v + ": expected FIELD=v1,v2,...");
      std::vector<json> values;
      std::stringstream list(v.substr(eq + 1));
      std::string item;
      while (std::getline(list, item, ',')) values.push_back(parse_value(item));
      vary.push_back({v.substr(0, eq), values});
    } else if (a[i] == "-o" && i + 1 < a.size()) out = a[++i];
    else if (a[i] == "--key-prefix" && i + 1 < a.size()) prefix = a[++i];
    else if (a[i] == "--resume") resume = true;
    else if (spec_path.empty() && a[i][0] != '-') spec_path = a[i];
    else throw ClientError(usage, 0, std::string("sweep: unexpected ") + a[i]);
  }
  if (spec_path.empty() || vary.empty()) throw ClientError(usage, 0, "sweep needs SPEC.json and at least one --vary");
  if (resume && out.empty()) throw ClientError(usage, 0, "sweep --resume needs -o FILE.csv (the CSV it resumes from)");
  // Rows an earlier run of this sweep finished (on this server or another): kept, not run again.
  const auto resumed = resume ? succeeded_rows(out) : std::map<std::string, std::map<std::string, std::string>>{};
  const json base = json::parse(read_file(spec_path), nullptr, false);
  if (!base.is_object()) throw ClientError(usage, 0, spec_path + " is not a JSON object");

  // The cartesian product, first --vary slowest.
  std::vector<std::vector<std::size_t>> combos{{}};
  for (const auto& [field, values] : vary) {
    std::vector<std::vector<std::size_t>> next;
    for (const auto& c0 : combos)
      for (std::size_t k = 0; k < values.size(); ++k) {
        next.push_back(c0);
        next.back().push_back(k);
      }
    combos = next;
  }
  std::vector<std::string> ids, hashes;
  std::vector<const std::map<std::string, std::string>*> kept;  // per combination: its resumed row, or none
  for (std::size_t n = 0; n < combos.size(); ++n) {
    json spec = base;
    for (std::size_t f = 0; f < vary.size(); ++f) set_path(spec, vary[f].first, vary[f].second[combos[n][f]]);
    hashes.push_back(recoat::sha256_hex(spec.dump()));
    if (const auto it = resumed.find(hashes.back()); it != resumed.end()) {
      kept.push_back(&it->second);
      ids.push_back(it->second.at("job"));
      std::fprintf(stderr, "kept %zu/%zu: %s (succeeded in %s)\n", n + 1, combos.size(), ids.back().c_str(), out.c_str());
      continue;
    }
    kept.push_back(nullptr);
    // Retries on a full queue; the key makes a retried or repeated submission the same job. By
    // default it is the canonical spec's hash (dump() sorts keys), so a sweep run again (after a
    // crash, or to rebuild its CSV) reuses its finished jobs; one that failed or was cancelled is
    // submitted anew under the next "-retry-K" key, so a re-run retries exactly those.
    const std::string text = spec.dump();
    const std::string key0 = prefix.empty() ? "spec-" + hashes.back() : prefix + std::to_string(n);
    json job;
    bool reused = false;
    for (int retry = 0;; ++retry) {
      const std::string key = retry ? key0 + "-retry-" + std::to_string(retry) : key0;
      bool created = false;
      job = c.submit(text, key, 1000, &created);
      reused = !created;
      const std::string state = job["state"];
      if (created || (state != "failed" && state != "cancelled") || retry >= 50) break;
    }
    ids.push_back(job["id"]);
    std::fprintf(stderr, "submitted %zu/%zu: %s%s\n", n + 1, combos.size(), ids.back().c_str(),
                 reused ? " (the same spec's earlier job, reused)" : "");
  }
  std::vector<json> final(ids.size());
  std::size_t done = 0;
  while (done < ids.size()) {
    done = 0;
    std::size_t running = 0;
    for (std::size_t n = 0; n < ids.size(); ++n) {
      if (kept[n]) final[n] = {{"state", "succeeded"}, {"error", nullptr}};
      else if (final[n].is_null() || !finished(final[n])) final[n] = c.job(ids[n]);
      done += finished(final[n]);
      running += final[n]["state"] == "running";
    }
    std::fprintf(stderr, isatty(STDERR_FILENO) ? "\rsweep: %zu/%zu done, %zu running   " : "sweep: %zu/%zu done, %zu running\n",
                 done, ids.size(), running);
    if (done < ids.size()) std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  if (isatty(STDERR_FILENO)) std::fputc('\n', stderr);

  std::vector<std::map<std::string, std::string>> rows(ids.size());
  std::set<std::string> columns;
  int rc = ok;
  std::set<std::string> fixed = {"job", "state", "error", "spec_sha256"};
  for (const auto& [field, values] : vary) fixed.insert(field);
  for (std::size_t n = 0; n < ids.size(); ++n) {
    if (kept[n]) {
      for (const auto& [k, v] : *kept[n])
        if (!fixed.count(k)) rows[n][k] = v;
    } else if (final[n]["state"] == "succeeded") {
      flatten(c.metrics(ids[n]), "", rows[n]);
    } else {
      rc = exit_for_state(final[n]["state"]);
    }
    for (const auto& [k, v] : rows[n]) columns.insert(k);
  }
  std::ostringstream csv;
  csv << "job";
  for (const auto& [field, values] : vary) csv << ',' << csv_cell(field);
  csv << ",state,spec_sha256";
  for (const auto& k : columns) csv << ',' << csv_cell(k);
  csv << ",error\n";
  for (std::size_t n = 0; n < ids.size(); ++n) {
    csv << ids[n];
    for (std::size_t f = 0; f < vary.size(); ++f) {
      const json& v = vary[f].second[combos[n][f]];
      csv << ',' << csv_cell(v.is_string() ? v.get<std::string>() : v.dump());
    }
    csv << ',' << final[n]["state"].get<std::string>() << ',' << hashes[n];
    for (const auto& k : columns) csv << ',' << csv_cell(rows[n].count(k) ? rows[n][k] : "");
    csv << ',' << csv_cell(final[n]["error"].is_string() ? final[n]["error"].get<std::string>() : "") << '\n';
  }
  if (out.empty()) {
    std::fputs(csv.str().c_str(), stdout);
  } else {
    std::ofstream(out + ".part") << csv.str();
    fs::rename(out + ".part", out);
    std::fprintf(stderr, "wrote %s (%zu rows)\n", out.c_str(), ids.size());
  }
  (void)o;
  return rc;
}

int run(const Options& o) {
  const auto& a = o.args;
  if (a.empty()) throw ClientError(usage, 0, "no command");
  const std::string cmd = a[0];
  ServiceClient c(o.server, o.token);
  auto need = [&](std::size_t n) {
    if (a.size() < n + 1) throw ClientError(usage, 0, cmd + ": missing argument");
  };
  if (cmd == "submit") {
    need(1);
    std::string spec, key;
    bool wait = false;
    for (std::size_t i = 1; i < a.size(); ++i) {
      if (a[i] == "--wait") wait = true;
      else if (a[i] == "--key" && i + 1 < a.size()) key = a[++i];
      else if (spec.empty()) spec = a[i];
      else throw ClientError(usage, 0, "submit: unexpected " + a[i]);
    }
    json j = c.submit(read_file(spec), key);
    if (!wait) {
      print(o, j, j["id"].get<std::string>() + "\n");
      return ok;
    }
    j = wait_for(c, j["id"], 0, o.json_out);
    print(o, j, status_line(j) + outcome_text(j));
    return exit_for_state(j["state"]);
  }
  if (cmd == "status") {
    need(1);
    const json j = c.job(a[1]);
    print(o, j, status_line(j) + outcome_text(j));
    return ok;
  }
  if (cmd == "list") {
    std::string state;
    int limit = 50;
    bool all = false;
    for (std::size_t i = 1; i < a.size(); ++i) {
      if (a[i] == "--state" && i + 1 < a.size()) state = a[++i];
      else if (a[i] == "--limit" && i + 1 < a.size()) limit = std::atoi(a[++i].c_str());
      else if (a[i] == "--all") all = true;
      else throw ClientError(usage, 0, "list: unexpected " + a[i]);
    }
    json jobs = json::array();
    std::string token;
    do {
      const json page = c.list(state, limit, token);
      for (const auto& j : page["jobs"]) jobs.push_back(j);
      token = page["next_page_token"].is_string() ? page["next_page_token"].get<std::string>() : "";
    } while (all && !token.empty());
    std::string text;
    for (const auto& j : jobs) text += status_line(j);
    print(o, jobs, text);
    return ok;
  }
  if (cmd == "wait") {
    need(1);
    double timeout = 0;
    for (std::size_t i = 2; i < a.size(); ++i)
      if (a[i] == "--timeout" && i + 1 < a.size()) timeout = std::atof(a[++i].c_str());
      else throw ClientError(usage, 0, "wait: unexpected " + a[i]);
    const json j = wait_for(c, a[1], timeout, o.json_out);
    print(o, j, status_line(j) + outcome_text(j));
    return exit_for_state(j["state"]);
  }
  if (cmd == "metrics") {
    need(1);
    const json m = c.metrics(a[1]);
    std::printf("%s\n", m.dump(2).c_str());
    return ok;
  }
  if (cmd == "fetch") {
    need(1);
    std::string dir;
    for (std::size_t i = 2; i < a.size(); ++i)
      if (a[i] == "-o" && i + 1 < a.size()) dir = a[++i];
      else throw ClientError(usage, 0, "fetch: unexpected " + a[i]);
    if (dir.empty()) throw ClientError(usage, 0, "fetch: -o DIR is required");
    fs::create_directories(dir);
    const json m = c.files(a[1]);
    for (const auto& f : m["files"]) {
      c.download(f["href"], fs::path(dir) / f["name"].get<std::string>(), f["sha256"]);
      if (!o.json_out) std::printf("%s  %llu bytes  sha256 ok\n", f["name"].get<std::string>().c_str(), f["size"].get<unsigned long long>());
    }
    if (o.json_out) std::printf("%s\n", m.dump(2).c_str());
    return ok;
  }
  if (cmd == "cancel") {
    need(1);
    const json j = c.cancel(a[1]);
    print(o, j, j.is_null() ? a[1] + " deleted\n" : status_line(j) + (j["state"] == "running" ? "cancel requested\n" : ""));
    return ok;
  }
  if (cmd == "sweep") return cmd_sweep(c, o, a);
  throw ClientError(usage, 0, "unknown command " + cmd);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (const char* s = std::getenv("RECOAT_SERVER")) o.server = s;
  if (const char* t = std::getenv("RECOAT_TOKEN")) o.token = t;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--server" && i + 1 < argc) o.server = argv[++i];
    else if (k == "--token" && i + 1 < argc) o.token = argv[++i];
    else if (k == "--json") o.json_out = true;
    else if (k == "-h" || k == "--help") return std::fputs(kUsage, stdout), 0;
    else o.args.push_back(k);
  }
  try {
    return run(o);
  } catch (const ClientError& e) {
    std::fprintf(stderr, "recoat-client: %s\n", e.what());
    if (e.exit == usage && e.status == 0) std::fputs(kUsage, stderr);
    return e.exit;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "recoat-client: %s\n", e.what());
    return failure;
  }
}
