#include <atomic>
#include "montecarlo/campaign.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <tuple>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include "montecarlo/config.hpp"
#include "montecarlo/json_reader.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/record_fields.hpp"
#include "montecarlo/version.hpp"

namespace fs = std::filesystem;

namespace pfmc {

using nlohmann::json;
using namespace detail;

json merge_dispersions(const json& base, const json& patch) {
  if (!patch.is_object()) return patch;
  json out = base.is_object() ? base : json::object();
  for (auto it = patch.begin(); it != patch.end(); ++it) {
    if (it.value().is_null()) out.erase(it.key());
    else if (it.value().is_object() && !it.value().contains("dist") && out.contains(it.key()))
      out[it.key()] = merge_dispersions(out[it.key()], it.value());
    else out[it.key()] = it.value();  // a distribution (or a value) replaces the campaign's whole
  }
  return out;
}

Campaign parse_campaign(const json& j, const std::string& file, const std::string& base_dir) {
  std::vector<ConfigProblem> problems;
  Reader rd(file, problems);
  Campaign c;
  c.file = file;
  if (!rd.object(j, "", {"kind", "name", "description", "scenario", "runs", "seed", "max_failure_rate", "cases",
                         "dispersions", "primary_endpoints", "stop_when"}))
    throw ConfigError(problems);
  rd.choice(j, "kind", "", "campaign", {"campaign"});
  if (j.contains("description")) rd.string(j, "description", "", "");
  c.name = rd.string(j, "name", "", c.name);
  c.runs = static_cast<std::uint64_t>(rd.integer(j, "runs", "", 1, 1, 10000000));
  if (!j.contains("runs")) rd.fail("/runs", "a run count (required)", "nothing");
  if (!j.contains("seed")) rd.fail("/seed", "a campaign seed, a non-negative integer (required)", "nothing");
  else if (!j["seed"].is_number_unsigned() && !(j["seed"].is_number_integer() && j["seed"].get<long long>() >= 0))
    rd.fail("/seed", "a non-negative integer", show(j["seed"]));
  else c.seed = j["seed"].get<std::uint64_t>();
  c.max_failure_rate = rd.number(j, "max_failure_rate", "", c.max_failure_rate, kUnit);
  if (j.contains("primary_endpoints")) {
    std::string names;
    for (const RecordField* f : directed_metrics()) names += std::string(names.empty() ? "" : ", ") + std::string(f->name);
    for (const RecordEvent& e : record_events()) names += ", " + std::string(e.name);
    const json& p = j["primary_endpoints"];
    if (!p.is_array() || p.empty()) rd.fail("/primary_endpoints", "a non-empty array of metric or event names (" + names + ")", show(p));
    else
      for (std::size_t k = 0; k < p.size(); ++k) {
        const bool known = p[k].is_string() && (find_record_event(p[k].get<std::string>()) != nullptr ||
                                                 [&] {
                                                   for (const RecordField* f : directed_metrics())
                                                     if (f->name == p[k].get<std::string>()) return true;
                                                   return false;
                                                 }());
        if (!known) rd.fail("/primary_endpoints/" + std::to_string(k), "a metric or event name (" + names + ")", show(p[k]));
        else if (std::find(c.primary_endpoints.begin(), c.primary_endpoints.end(), p[k].get<std::string>()) != c.primary_endpoints.end())
          rd.fail("/primary_endpoints/" + std::to_string(k), "a name not already listed", show(p[k]));
        else c.primary_endpoints.push_back(p[k].get<std::string>());
      }
  }

  // The base scenario: a path relative to the campaign file, or inline.
  if (!j.contains("scenario")) {
    rd.fail("/scenario", "a scenario file path or an inline scenario object", "nothing");
    throw ConfigError(problems);
  }
  std::string scenario_label = file + " /scenario";
  if (j["scenario"].is_string()) {
    const fs::path p = fs::path(base_dir) / j["scenario"].get<std::string>();
    scenario_label = p.string();
    try {
      c.base_scenario = read_json_file(p.string());
    } catch (const ConfigError& e) {
      for (auto pr : e.problems()) {
        pr.expected += " (from " + file + " /scenario)";
        problems.push_back(pr);
      }
      throw ConfigError(problems);
    }
  } else if (j["scenario"].is_object()) {
    c.base_scenario = j["scenario"];
  } else {
    rd.fail("/scenario", "a scenario file path or an inline scenario object", show(j["scenario"]));
    throw ConfigError(problems);
  }
  try {
    c.base = parse_scenario(c.base_scenario, scenario_label);
  } catch (const ConfigError& e) {
    problems.insert(problems.end(), e.problems().begin(), e.problems().end());
  }

  // Cases: merge patches over the base. Without any, one case "nominal".
  json cases = j.contains("cases") ? j["cases"] : json::array({json{{"name", "nominal"}, {"patch", json::object()}}});
  if (!cases.is_array() || cases.empty()) {
    rd.fail("/cases", "a non-empty array of {\"name\": …, \"patch\": {…}}", show(cases));
    throw ConfigError(problems);
  }
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const std::string ptr = "/cases/" + std::to_string(k);
    if (!rd.object(cases[k], ptr, {"name", "patch", "dispersions"})) continue;
    CampaignCase cc;
    cc.name = rd.string(cases[k], "name", ptr, "");
    if (cc.name.empty() || cc.name.find_first_of(" \t\n/\"") != std::string::npos)
      rd.fail(ptr + "/name", "a case name without spaces, quotes or slashes", cases[k].contains("name") ? show(cases[k]["name"]) : "nothing");
    for (const CampaignCase& other : c.cases)
      if (other.name == cc.name) rd.fail(ptr + "/name", "a name no other case has", show(cases[k]["name"]));
    cc.patch = cases[k].contains("patch") ? cases[k]["patch"] : json::object();
    if (!cc.patch.is_object()) {
      rd.fail(ptr + "/patch", "an object (a JSON merge patch over the scenario)", show(cc.patch));
      continue;
    }
    json patched = c.base_scenario;
    patched.merge_patch(cc.patch);
    try {
      cc.scenario = parse_scenario(patched, file + " " + ptr + "/patch applied to the scenario");
      if (problems.empty() && cc.scenario.n_parafoils != c.base.n_parafoils)
        rd.fail(ptr + "/patch", "the base scenario's number of parafoils (" + std::to_string(c.base.n_parafoils) + ")",
                std::to_string(cc.scenario.n_parafoils));
    } catch (const ConfigError& e) {
      problems.insert(problems.end(), e.problems().begin(), e.problems().end());
    }
    if (cases[k].contains("dispersions")) {
      cc.dispersions_patch = cases[k]["dispersions"];
      if (!cc.dispersions_patch.is_object())
        rd.fail(ptr + "/dispersions", "an object (a JSON merge patch over the campaign's /dispersions)", show(cc.dispersions_patch));
    }
    c.cases.push_back(std::move(cc));
  }
  c.dispersions_json = j.contains("dispersions") ? j["dispersions"] : json::object();
  c.dispersions = parse_dispersions(c.dispersions_json, file, "/dispersions", problems);
  if (!problems.empty()) throw ConfigError(problems);
  for (std::size_t k = 0; k < c.cases.size(); ++k) {
    CampaignCase& cc = c.cases[k];
    const std::string ptr = "/cases/" + std::to_string(k);
    if (cc.dispersions_patch.empty()) {
      cc.dispersions = c.dispersions;
    } else {
      const json merged = merge_dispersions(c.dispersions_json, cc.dispersions_patch);
      cc.dispersions = parse_dispersions(merged, file + " " + ptr + "/dispersions applied to /dispersions", "/dispersions", problems);
    }
    // A scenario value that a dispersion replaces in every run cannot be patched: the case would
    // fly the same inputs as the others while saying otherwise.
    const auto overridden = [&](const char* key, bool set, const char* dispersion) {
      if (set && cc.patch.contains("wind") && cc.patch["wind"].is_object() && cc.patch["wind"].contains("mean") &&
          cc.patch["wind"]["mean"].is_object() && cc.patch["wind"]["mean"].contains(key))
        rd.fail(ptr + "/patch/wind/mean/" + key,
                std::string("no value: ") + dispersion + " replaces it in every run; patch the case's dispersion instead (" +
                    ptr + "/dispersions" + std::string(dispersion).substr(std::string("/dispersions").size()) + ")",
                show(cc.patch["wind"]["mean"][key]));
    };
    overridden("speed_mps", cc.dispersions.wind_speed_set, "/dispersions/mean_wind/speed_mps");
    overridden("toward_deg", cc.dispersions.wind_toward_set, "/dispersions/mean_wind/toward_deg");
  }
  if (!problems.empty()) throw ConfigError(problems);
  // The draws are sized by the base scenario and applied to every case.
  for (std::size_t k = 0; k < c.cases.size(); ++k) {
    const Scenario& s = c.cases[k].scenario;
    if (s.terrain.peaks.size() != c.base.terrain.peaks.size())
      rd.fail("/cases/" + std::to_string(k) + "/patch", "the base scenario's number of peaks (" + std::to_string(c.base.terrain.peaks.size()) +
              "): the terrain dispersions are drawn per base peak", std::to_string(s.terrain.peaks.size()));
    // A glide-ratio spread must keep every parafoil's planning glide strictly inside its range.
    const auto [g_lo, g_hi] = c.cases[k].dispersions.glide_ratio_scale.support();
    for (const VehicleParams& v : s.vehicles)
      if (!(v.steep_glide_ratio * g_hi < s.energy.planning_glide_ratio && s.energy.planning_glide_ratio < v.shallow_glide_ratio * g_lo)) {
        rd.fail("/dispersions/vehicle/glide_ratio_scale",
                "a spread that keeps planning_glide_ratio " + fmt(s.energy.planning_glide_ratio) + " between steep and shallow glide for every parafoil of case " +
                    c.cases[k].name + " (scaled range " + fmt(v.steep_glide_ratio * g_hi) + " to " + fmt(v.shallow_glide_ratio * g_lo) + ")",
                "[" + fmt(g_lo) + ", " + fmt(g_hi) + "]");
        break;
      }
  }
  // A terrain family is tried against the base geometry here: validate draws trial terrains.
  if (problems.empty()) check_terrain_family(c.dispersions, c.base, file, problems);
  for (const CampaignCase& cc : c.cases)
    if (problems.empty() && cc.dispersions_patch.contains("terrain"))
      check_terrain_family(cc.dispersions, c.base, file + " (case " + cc.name + ")", problems);
  if (!problems.empty()) throw ConfigError(problems);

  json cs = json::array();
  for (const CampaignCase& cc : c.cases) {
    cs.push_back({{"name", cc.name}, {"patch", cc.patch}});
    if (!cc.dispersions_patch.empty()) cs.back()["dispersions"] = cc.dispersions_patch;
  }
  c.resolved = {{"kind", "campaign"}, {"name", c.name},   {"scenario", c.base_scenario}, {"runs", c.runs},
                {"seed", c.seed},     {"cases", cs},      {"dispersions", c.dispersions_json},
                {"max_failure_rate", c.max_failure_rate}};
  if (!c.primary_endpoints.empty()) c.resolved["primary_endpoints"] = c.primary_endpoints;
  if (j.contains("stop_when")) {
    const json& w = j["stop_when"];
    if (rd.object(w, "/stop_when", {"statistic", "half_width", "min_runs", "look_every", "cases"})) {
      c.stop.enabled = true;
      std::string events;
      for (const RecordEvent& e : record_events()) events += std::string(e.name) + ", ";
      c.stop.statistic = rd.string(w, "statistic", "/stop_when", "");
      if (!find_record_event(c.stop.statistic) && c.stop.statistic != "cep50_m" && c.stop.statistic != "cep90_m")
        rd.fail("/stop_when/statistic", "an event (" + events + ") or cep50_m or cep90_m",
                w.contains("statistic") ? show(w["statistic"]) : "nothing");
      if (!w.contains("half_width")) rd.fail("/stop_when/half_width", "the half-width to reach (required)", "nothing");
      c.stop.half_width = rd.number(w, "half_width", "/stop_when", 0.0, {0.0, 1e6, true, false});
      c.stop.min_runs = static_cast<std::uint64_t>(rd.integer(w, "min_runs", "/stop_when", 100, 10, 10000000));
      c.stop.look_every = static_cast<std::uint64_t>(rd.integer(w, "look_every", "/stop_when", 100, 1, 10000000));
      if (w.contains("cases")) {
        if (!w["cases"].is_array()) rd.fail("/stop_when/cases", "an array of case names", show(w["cases"]));
        else
          for (std::size_t k = 0; k < w["cases"].size(); ++k) {
            const json& n = w["cases"][k];
            bool known = false;
            for (const CampaignCase& cc : c.cases) known |= n.is_string() && n.get<std::string>() == cc.name;
            if (!known) rd.fail("/stop_when/cases/" + std::to_string(k), "the name of a case of this campaign", show(n));
            else c.stop.cases.push_back(n.get<std::string>());
          }
      }
      c.resolved["stop_when"] = w;
    }
    if (!problems.empty()) throw ConfigError(problems);
  }
  return c;
}

Campaign load_campaign(const std::string& path) {
  return parse_campaign(read_json_file(path), path, fs::path(path).parent_path().string());
}

std::string dispersion_hash(const Campaign& c) {
  // What the draws depend on: seed, dispersions, and the nominal geometry
  // used for sizes and terrain rejection. Gains and gust levels do not enter.
  const json& s = c.base_scenario;
  json key = {{"seed", c.seed}, {"dispersions", c.dispersions_json}};
  json patches = json::object();
  for (const CampaignCase& cc : c.cases)
    if (!cc.dispersions_patch.empty()) patches[cc.name] = cc.dispersions_patch;
  if (!patches.empty()) key["case_dispersions"] = patches;  // absent otherwise: existing hashes keep their value
  for (const char* k : {"parafoils", "terrain", "target_m"})
    if (s.contains(k)) key[k] = s[k];
  if (s.contains("formation") && s["formation"].contains("landing_offsets_m")) key["landing"] = s["formation"]["landing_offsets_m"];
  else if (s.contains("formation") && s["formation"].contains("offsets_m")) key["landing"] = s["formation"]["offsets_m"];
  return config_hash(key);
}

namespace {

json gusts_json(const GustParams& g) {
  json j = {{"model", name_of(kGustModels, g.model)}};
  switch (g.model) {  // the intensity that tells two levels apart
    case GustModelKind::none: break;
    case GustModelKind::paper: j["mean_speed_mps"] = g.paper_mean_speed_mps; break;
    case GustModelKind::dryden:
      j["w20_mps"] = g.dryden_w20_mps;
      j["sigma_high_mps"] = g.dryden_sigma_high_mps;
      break;
  }
  return j;
}

/// The hash of what decides the records; the run count is left out so that
/// a resumed campaign may be extended with --runs.
std::string records_hash(const Campaign& c) {
  json r = c.resolved;
  r.erase("runs");
  r.erase("primary_endpoints");  // what the comparison tests, not what the runs are
  r.erase("stop_when");          // how many runs, not what they are
  return config_hash(r);
}

}  // namespace

json sampled_inputs(const Campaign& c, std::uint64_t run, std::size_t case_index) {
  const RunDraws dr = draw_run(c.cases[case_index].dispersions, c.base, c.seed, run);
  const Scenario& sc = c.cases[case_index].scenario;
  return inputs_json(apply_draws(dr, sc, c.seed, run), dr);
}

namespace {
// Constant-initialised (-1: not set, the widest set this processor runs), so a
// static initialiser elsewhere that sets it cannot run before it and be undone:
// the sanitizer build's link order showed that a dynamic initialiser could.
std::atomic<int> g_step_isa{-1};
}  // namespace

void set_step_isa(lanes::Isa isa) { g_step_isa.store(static_cast<int>(isa)); }
lanes::Isa step_isa() {
  const int isa = g_step_isa.load();
  return isa < 0 ? lanes::widest_isa() : static_cast<lanes::Isa>(isa);
}

json simulate_record(const Campaign& c, std::uint64_t run, std::size_t case_index, StepObserver* observer,
                     double wall_clock_limit_s) {
  const RunDraws dr = draw_run(c.cases[case_index].dispersions, c.base, c.seed, run);
  const Scenario& sc = c.cases[case_index].scenario;
  const RunInputs in = apply_draws(dr, sc, c.seed, run);
  const RunResult r = simulate(sc, in, observer, step_isa(), PairSearch::near, wall_clock_limit_s);
  return run_record(r, run, c.cases[case_index].name, sc.gusts, in, dr);
}

json run_record(const RunResult& r, std::uint64_t run, const std::string& case_name, const GustParams& gusts,
                const RunInputs& in, const RunDraws& draws) {
  json rec = record_json(r);
  rec["run"] = run;
  rec["case"] = case_name;
  rec["gusts"] = gusts_json(gusts);
  rec["inputs"] = inputs_json(in, draws);
  return rec;
}

RunDraws nominal_draws(const Scenario& sc) {
  RunDraws d;
  const std::size_t n = static_cast<std::size_t>(sc.n_parafoils);
  d.airspeed_scale.assign(n, 1.0);
  d.glide_ratio_scale.assign(n, 1.0);
  return d;
}

json case_scenario_json(const Campaign& c, std::size_t case_index) {
  json s = c.base_scenario;
  s.merge_patch(c.cases[case_index].patch);
  return s;
}

json runs_header(const Campaign& c) {
  json cases = json::array();
  for (const CampaignCase& cc : c.cases) cases.push_back(cc.name);
  json prov = static_provenance();
  prov["config_hash"] = records_hash(c);
  prov["campaign_seed"] = c.seed;
  json h = {{"kind", "pfmc_runs_header"}, {"campaign", c.name},        {"configured_runs", c.runs},
          {"cases", cases},             {"seed", c.seed},            {"config_hash", records_hash(c)},
          {"dispersion_hash", dispersion_hash(c)}, {"provenance", prov}};
  if (!c.primary_endpoints.empty()) h["primary_endpoints"] = c.primary_endpoints;
  return h;
}

namespace {

/// Reads an existing runs.jsonl for --resume through the one reader: checks
/// that the header is this campaign's and returns the byte length of its
/// complete runs and how many there are.
std::pair<std::uintmax_t, std::uint64_t> scan_for_resume(const Campaign& c, const fs::path& dir, const json& want_header) {
  const std::string file = (dir / "runs.jsonl").string();
  const auto check = [&](const json& h) {
    const std::string want = records_hash(c);
    if (h["config_hash"] != want)
      throw Error(ErrorKind::bad_input, file + ": was written by another configuration (config hash " +
                                            h["config_hash"].get<std::string>() + ", this campaign " + want +
                                            "); refusing to resume");
    // Records of another simulation code would mix two models in one campaign.
    const std::string had = h["provenance"]["model_hash"].get<std::string>();
    if (had != kPfmcModelHash)
      throw Error(ErrorKind::bad_input, file + ": was written by another version of the simulation code (model hash " + had +
                                            ", this build " + kPfmcModelHash + "); refusing to resume (start it again in a new --out)");
    // The hash covers the campaign; these say the header itself was not edited.
    if (h.value("shard", json()) != want_header.value("shard", json()))
      throw Error(ErrorKind::bad_input, file + ":1: /shard: expected " + want_header.value("shard", json()).dump() +
                                            " (this command's shard; null: not sharded), got " + h.value("shard", json()).dump() +
                                            "; refusing to resume (resume with the --shard and --runs the folder was started with)");
    for (const char* key : {"cases", "seed", "dispersion_hash", "campaign"})
      if (h[key] != want_header[key])
        throw Error(ErrorKind::bad_input, file + ":1: /" + std::string(key) + ": expected " + want_header[key].dump() +
                                              " (this campaign's), got " + h[key].dump() + "; refusing to resume");
  };
  const RunsFileSummary s = read_runs_file(dir.string(), check, [](const json&) {});
  return {s.complete_bytes, s.complete_runs};
}


}  // namespace

namespace {


}  // namespace

std::pair<std::uint64_t, std::uint64_t> shard_runs(const Shard& shard, std::uint64_t total) {
  if (shard.count == 0) return {0, total};
  // Products stay below 2^64: total ≤ 10^7 runs, and index < count ≤ total.
  return {shard.index * total / shard.count, (shard.index + 1) * total / shard.count};
}

json shard_json(const Shard& shard, std::uint64_t total) {
  const auto [first, end] = shard_runs(shard, total);
  return {{"index", shard.index}, {"count", shard.count}, {"runs", total}, {"first_run", first}, {"end_run", end}};
}

RunsFile::RunsFile(const Campaign& c, const std::string& out_dir, const RunnerOptions& opt) {
  const std::uint64_t all_runs = opt.runs ? opt.runs : c.runs;
  if (opt.shard.count > 0 && !(opt.shard.index < opt.shard.count && opt.shard.count <= all_runs))
    throw Error(ErrorKind::bad_input, "--shard: expected I/N with 0 <= I < N <= " + std::to_string(all_runs) + " (the runs), got " +
                                          std::to_string(opt.shard.index) + "/" + std::to_string(opt.shard.count));
  std::tie(first_, end_) = shard_runs(opt.shard, all_runs);
  json header = runs_header(c);
  if (opt.shard.count > 0) header["shard"] = shard_json(opt.shard, all_runs);
  const fs::path file = fs::path(out_dir) / "runs.jsonl";
  path_ = file.string();
  fs::create_directories(out_dir);
  next_ = first_;
  const bool has_records = fs::exists(file) && fs::file_size(file) > 0;
  if (opt.resume && has_records) {
    const auto [bytes, runs_found] = scan_for_resume(c, out_dir, header);
    fs::resize_file(file, bytes);
    next_ = first_ + std::min(runs_found, end_ - first_);
  } else if (fs::exists(file) && !opt.resume) {
    throw Error(ErrorKind::bad_input, path_ + " already exists: use --resume to continue it or another --out");
  } else {
    write_file_atomic(path_, header.dump() + "\n");  // absent, or empty from a kill before any header
  }
  resumed_ = next_ - first_;
  write_file_atomic((fs::path(out_dir) / "campaign.json").string(), c.resolved.dump(2) + "\n");  // for replay
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw Error(ErrorKind::runtime, "cannot write " + path_ + ": " + std::strerror(errno));
}

RunsFile::~RunsFile() {
  if (fd_ >= 0) ::close(fd_);
}

void RunsFile::append(const std::string& records, std::uint64_t runs) {
  std::size_t done = 0;
  while (done < records.size()) {
    const ssize_t w = ::write(fd_, records.data() + done, records.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) throw Error(ErrorKind::runtime, "write to " + path_ + " failed: " + std::strerror(errno));
    done += static_cast<std::size_t>(w);
  }
  if (::fdatasync(fd_) != 0) throw Error(ErrorKind::runtime, "sync of " + path_ + " failed: " + std::strerror(errno));
  next_ += runs;
}

std::string simulate_block(const Campaign& c, std::uint64_t begin, std::uint64_t end, const RunnerOptions& opt) {
  const std::size_t nc = c.cases.size();
  const std::size_t items = static_cast<std::size_t>(end - begin) * nc;
  std::vector<std::string> lines(items);
  std::vector<char> done(items, 0);  // per record: simulated (read through std::atomic_ref)
  // The hand-over of a block to the workers and of each record back, as
  // atomics in pfmc's own code. oneTBB orders both already, but inside
  // libtbb.so, which Debian ships uninstrumented: ThreadSanitizer sees only
  // these (scripts/sanitize.sh). One load and one store per record.
  std::atomic<std::uint64_t> handed{0};
  handed.store(begin, std::memory_order_release);
  // A numerical failure is a status inside its record, never an exception.
  auto one = [&](std::size_t k) {
    (void)handed.load(std::memory_order_acquire);
    lines[k] = simulate_record(c, begin + k / nc, k % nc, nullptr, opt.run_timeout_s).dump() + '\n';
    std::atomic_ref<char>(done[k]).store(1, std::memory_order_release);
  };
  if (opt.threads == 1) {
    for (std::size_t k = 0; k < items; ++k) one(k);  // the serial reference path
  } else {
    oneapi::tbb::parallel_for(std::size_t(0), items, one);
  }
  std::string block;
  for (std::size_t k = 0; k < items; ++k) {
    if (std::atomic_ref<char>(done[k]).load(std::memory_order_acquire) != 1)
      throw Error(ErrorKind::runtime, "internal error: record " + std::to_string(k) + " of a block was not simulated");
    block += lines[k];
  }
  return block;
}

namespace {

std::unique_ptr<oneapi::tbb::global_control> thread_limit(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<oneapi::tbb::global_control>(oneapi::tbb::global_control::max_allowed_parallelism,
                                                       static_cast<std::size_t>(threads));
}

void progress_line(const RunsFile& f, double elapsed_s) {
  const std::uint64_t done = f.next() - f.first(), total = f.end() - f.first();
  const double rate = elapsed_s > 0.0 ? static_cast<double>(done - f.resumed()) / elapsed_s : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(total - done) / rate : 0.0;
  std::fprintf(stderr, "\r[pfmc] %llu/%llu runs, %.1f runs/s, ETA %.0f s   ", static_cast<unsigned long long>(done),
               static_cast<unsigned long long>(total), rate, eta);
  std::fflush(stderr);
}

}  // namespace

RunnerResult run_campaign(const Campaign& c, const std::string& out_dir, const RunnerOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  RunsFile out(c, out_dir, opt);
  const auto gc = thread_limit(opt.threads);
  RunnerResult res;
  res.runs_resumed = out.resumed();
  constexpr std::uint64_t kBlockRuns = 64;  // records are written and synced per block
  while (out.next() < out.end()) {
    if (opt.stop_requested && opt.stop_requested->load() != 0) {
      res.interrupted = true;
      break;
    }
    const std::uint64_t end = std::min(out.end(), out.next() + kBlockRuns);
    out.append(simulate_block(c, out.next(), end, opt), end - out.next());
    if (opt.progress) progress_line(out, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (opt.progress) std::fprintf(stderr, "\n");
  res.runs_done = out.next() - out.first();
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

void dry_run_campaign(const Campaign& c, const std::string& out_dir, std::uint64_t runs) {
  fs::create_directories(out_dir);
  const fs::path file = fs::path(out_dir) / "inputs.jsonl";
  const fs::path tmp = temp_path_for(file);
  try {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(ErrorKind::runtime, "cannot write " + tmp.string());
    out << runs_header(c).dump() << '\n';
    for (std::uint64_t run = 0; run < runs; ++run)
      for (std::size_t k = 0; k < c.cases.size(); ++k)
        out << json{{"run", run}, {"case", c.cases[k].name}, {"inputs", sampled_inputs(c, run, k)}}.dump() << '\n';
    if (!out.flush()) throw Error(ErrorKind::runtime, "write to " + tmp.string() + " failed");
  } catch (...) {
    fs::remove(tmp);
    throw;
  }
  fs::rename(tmp, file);
}

}  // namespace pfmc
