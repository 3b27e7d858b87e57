#include "montecarlo/sweep.hpp"

#include <filesystem>

#include "montecarlo/config.hpp"
#include "montecarlo/json_reader.hpp"
#include "montecarlo/record_fields.hpp"

namespace fs = std::filesystem;

namespace pfmc {

using nlohmann::json;
using namespace detail;

namespace {

bool valid_pointer(const std::string& p) {
  try {
    (void)json::json_pointer(p);
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

/// Why a grid pointer cannot be a key of a merge patch over the campaign's
/// scenario (or, under /dispersions/, its dispersions), or "" if it can: a
/// merge patch replaces an array whole, so a pointer may not pass through one
/// (an index of 4000000000 would otherwise build an array of that length),
/// nor below a number or a string.
std::string reach_problem(const std::string& pointer, const json& campaign) {
  static const std::string kDisp = "/dispersions/";
  const bool disp = pointer.rfind(kDisp, 0) == 0;
  const json* cur = disp ? (campaign.contains("dispersions") ? &campaign["dispersions"] : nullptr)
                         : (campaign.contains("scenario") ? &campaign["scenario"] : nullptr);
  std::string rest = disp ? pointer.substr(kDisp.size() - 1) : pointer;
  std::string walked = disp ? "/dispersions" : "";
  while (cur && !rest.empty()) {
    const std::size_t next = rest.find('/', 1);
    std::string token = rest.substr(1, next == std::string::npos ? std::string::npos : next - 1);
    rest = next == std::string::npos ? "" : rest.substr(next);
    walked += "/" + token;
    for (std::size_t at; (at = token.find("~1")) != std::string::npos;) token.replace(at, 2, "/");
    for (std::size_t at; (at = token.find("~0")) != std::string::npos;) token.replace(at, 2, "~");
    if (cur->is_array())
      return "a pointer that stays in objects (" + walked.substr(0, walked.rfind('/')) +
             " is an array, which a setting's merge patch replaces whole: give the whole array as the value)";
    if (!cur->is_object()) return "a pointer to a key of an object (" + walked.substr(0, walked.rfind('/')) + " is a " + cur->type_name() + ")";
    cur = cur->contains(token) ? &(*cur)[token] : nullptr;  // a key not there yet: the scenario's check says if it may be
  }
  return "";
}

/// "formation/rho0" of "/formation/rho0": the name a grid point shows.
std::string leaf(const std::string& pointer) { return pointer.substr(pointer.find_last_of('/') + 1); }

std::string value_text(const json& v) {
  std::string s = v.dump();
  for (char& c : s)
    if (c == '"' || c == ' ' || c == '/') c = '_';
  return s;
}

std::string objective_events() {
  std::string s;
  for (const RecordEvent& e : record_events()) {
    if (!s.empty()) s += ", ";
    s += e.name;
  }
  return s;
}

std::string objective_metrics() {
  std::string s;
  for (const RecordField* f : directed_metrics()) {
    if (!s.empty()) s += ", ";
    s += f->name;
  }
  return s;
}


/// The ranking criteria of /objective (default: collision, then landing_error_max_m:p95).
std::vector<Objective> parse_objective(const json& j, Reader& rd) {
  std::vector<Objective> out;
  const json objective = j.value("objective", json::array({"collision", "landing_error_max_m:p95"}));
  if (!objective.is_array() || objective.empty()) rd.fail("/objective", "a non-empty array of criteria", show(objective));
  else
    for (std::size_t k = 0; k < objective.size(); ++k) {
      const std::string ptr = "/objective/" + std::to_string(k);
      if (!objective[k].is_string()) {
        rd.fail(ptr, "a criterion such as \"collision\" or \"landing_error_max_m:p95\"", show(objective[k]));
        continue;
      }
      const std::string o = objective[k].get<std::string>();
      Objective ob;
      const auto colon = o.find(':');
      ob.name = o.substr(0, colon);
      ob.statistic = colon == std::string::npos ? "" : o.substr(colon + 1);
      // Events and metrics come from the table of record fields: a metric
      // ranks if it has a direction (compare tests the same ones).
      const RecordEvent* event = find_record_event(ob.name);
      const RecordField* metric = find_record_field(ob.name);
      const bool is_event = event != nullptr;
      const bool metric_ok = metric && metric->summarised == Summarised::per_run && metric->better != Better::none;
      const bool stat_ok = ob.statistic == "mean" || ob.statistic == "p50" || ob.statistic == "p95" || ob.statistic == "p99" ||
                           ob.statistic == "max" || ob.statistic == "min" || ob.statistic == "p05";
      if (is_event != ob.statistic.empty() || (!is_event && (!stat_ok || !metric_ok)))
        rd.fail(ptr, "an event (" + objective_events() + ") or metric:statistic (metrics " + objective_metrics() +
                         "; statistics mean, min, p05, p50, p95, p99, max)",
                show(objective[k]));
      ob.higher_is_better = is_event ? !event->occurrence_is_bad : metric_ok && metric->better == Better::higher;
      out.push_back(ob);
    }
  return out;
}

}  // namespace

Sweep load_sweep(const std::string& path) {
  const json j = read_json_file(path);
  const std::string dir = fs::path(path).parent_path().string();
  std::vector<ConfigProblem> problems;
  Reader rd(path, problems);
  Sweep sw;
  if (!rd.object(j, "", {"kind", "name", "description", "campaign", "case", "runs", "grid", "settings", "objective"}))
    throw ConfigError(problems);
  rd.choice(j, "kind", "", "sweep", {"sweep"});
  if (j.contains("description")) rd.string(j, "description", "", "");
  sw.name = rd.string(j, "name", "", sw.name);

  json campaign;
  std::string campaign_dir = dir;
  if (j.contains("campaign") && j["campaign"].is_string()) {
    const fs::path cp = fs::path(dir) / j["campaign"].get<std::string>();
    campaign = read_json_file(cp.string());
    campaign_dir = cp.parent_path().string();
  } else if (j.contains("campaign") && j["campaign"].is_object()) {
    campaign = j["campaign"];
  } else {
    rd.fail("/campaign", "a campaign file path or an inline campaign", j.contains("campaign") ? show(j["campaign"]) : "nothing");
    throw ConfigError(problems);
  }
  if (!campaign.is_object()) {
    rd.fail("/campaign", "a campaign: a JSON object", show(campaign));
    throw ConfigError(problems);
  }
  // Inline the scenario so the resolved sweep stands alone.
  if (campaign.contains("scenario") && campaign["scenario"].is_string())
    campaign["scenario"] = read_json_file((fs::path(campaign_dir) / campaign["scenario"].get<std::string>()).string());

  // The starting case's patch.
  json base_patch = json::object(), base_disp = json::object();
  const std::string start = rd.string(j, "case", "", "");
  if (!start.empty()) {
    bool found = false;
    const json cases_in = campaign.contains("cases") && campaign["cases"].is_array() ? campaign["cases"] : json::array();
    for (const auto& c : cases_in)
      if (c.is_object() && c.contains("name") && c["name"] == start) {
        base_patch = c.value("patch", json::object());
        base_disp = c.value("dispersions", json::object());
        found = true;
      }
    if (!found) rd.fail("/case", "the name of a case of the campaign", show(j["case"]));
  }
  // A setting: its name, scenario patch and dispersion patch (the latter only when non-empty,
  // so a sweep without dispersion settings keeps its bytes).
  const auto setting = [](const std::string& name, const json& patch, const json& disp) {
    json c = {{"name", name}, {"patch", patch}};
    if (!disp.empty()) c["dispersions"] = disp;
    return c;
  };
  json cases = json::array({setting("baseline", base_patch, base_disp)});
  if (j.contains("grid") == j.contains("settings")) {
    rd.fail("/grid", "exactly one of \"grid\" and \"settings\"", j.contains("grid") ? "both" : "neither");
  } else if (j.contains("grid")) {
    const json& g = j["grid"];
    std::vector<std::pair<std::string, std::vector<json>>> axes;
    if (!g.is_object() || g.empty()) rd.fail("/grid", "an object {\"/json/pointer\": [values…]}", show(g));
    else
      for (auto it = g.begin(); it != g.end(); ++it) {
        const std::string ptr = "/grid/" + it.key();
        if (it.key().empty() || it.key()[0] != '/')
          rd.fail(ptr, "a JSON pointer into the scenario (or into the dispersions, /dispersions/…), starting with /",
                  "\"" + it.key() + "\"");
        else if (it.key() == "/dispersions" || it.key() == "/dispersions/")
          rd.fail(ptr, "a pointer below /dispersions, e.g. /dispersions/mean_wind/speed_mps", "\"" + it.key() + "\"");
        else if (!it.value().is_array() || it.value().empty()) rd.fail(ptr, "a non-empty array of values", show(it.value()));
        else if (!valid_pointer(it.key()))
          rd.fail(ptr, "a JSON pointer (RFC 6901: \"~\" only as ~0 or ~1)", "\"" + it.key() + "\"");
        else if (const std::string why = reach_problem(it.key(), campaign); !why.empty())
          rd.fail(ptr, why, "\"" + it.key() + "\"");
        else axes.push_back({it.key(), it.value().get<std::vector<json>>()});
      }
    double settings = 1.0;
    for (const auto& ax : axes) settings *= static_cast<double>(ax.second.size());
    if (settings > static_cast<double>(kHardMaxSweepSettings)) {
      rd.fail("/grid", "a grid of at most " + std::to_string(kHardMaxSweepSettings) + " settings",
              std::to_string(static_cast<long long>(settings)) + " settings");
      axes.clear();
    }
    // Cartesian product, first axis slowest.
    std::vector<std::size_t> idx(axes.size(), 0);
    while (!axes.empty()) {
      json patch = base_patch, disp = base_disp;
      std::string name;
      for (std::size_t a = 0; a < axes.size(); ++a) {
        static const std::string kDisp = "/dispersions/";
        if (axes[a].first.rfind(kDisp, 0) == 0) disp[json::json_pointer(axes[a].first.substr(kDisp.size() - 1))] = axes[a].second[idx[a]];
        else patch[json::json_pointer(axes[a].first)] = axes[a].second[idx[a]];
        if (!name.empty()) name += ',';
        name += leaf(axes[a].first);
        name += '=';
        name += value_text(axes[a].second[idx[a]]);
      }
      cases.push_back(setting(name, patch, disp));
      std::size_t a = axes.size();
      while (a-- > 0) {
        if (++idx[a] < axes[a].second.size()) break;
        idx[a] = 0;
      }
      if (a == static_cast<std::size_t>(-1)) break;
    }
  } else {
    const json& s = j["settings"];
    if (!s.is_array() || s.empty()) rd.fail("/settings", "a non-empty array of {\"name\", \"patch\"}", show(s));
    else
      for (std::size_t k = 0; k < s.size(); ++k) {
        const std::string ptr = "/settings/" + std::to_string(k);
        if (!rd.object(s[k], ptr, {"name", "patch", "dispersions"})) continue;
        json patch = base_patch;
        if (s[k].contains("patch")) patch.merge_patch(s[k]["patch"]);
        const json disp = s[k].contains("dispersions") ? merge_dispersions(base_disp, s[k]["dispersions"]) : base_disp;
        cases.push_back(setting(rd.string(s[k], "name", ptr, "setting" + std::to_string(k)), patch, disp));
      }
  }
  sw.objective = parse_objective(j, rd);
  if (!problems.empty()) throw ConfigError(problems);

  campaign["cases"] = cases;
  campaign["name"] = sw.name;
  if (j.contains("runs")) campaign["runs"] = j["runs"];
  sw.campaign = parse_campaign(campaign, path + " (the sweep's campaign)", campaign_dir);
  sw.resolved = j;
  sw.resolved["campaign"] = sw.campaign.resolved;
  return sw;
}

Sweep read_resolved_sweep(const std::string& sweep_json, const std::string& campaign_json) {
  const json j = read_json_file(sweep_json);
  std::vector<ConfigProblem> problems;
  Reader rd(sweep_json, problems);
  Sweep sw;
  if (!rd.object(j, "", {"kind", "name", "description", "campaign", "case", "runs", "grid", "settings", "objective"}))
    throw ConfigError(problems);
  sw.name = rd.string(j, "name", "", sw.name);
  sw.objective = parse_objective(j, rd);
  if (!problems.empty()) throw ConfigError(problems);
  const std::string dir = fs::path(campaign_json).parent_path().string();
  sw.campaign = parse_campaign(read_json_file(campaign_json), campaign_json, dir);
  sw.resolved = j;
  return sw;
}

}  // namespace pfmc
