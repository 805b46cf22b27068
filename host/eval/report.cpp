#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "sim/conditions.h"
#include "util/error.h"
#include "util/plot.h"

namespace dpga::eval {

const std::vector<std::string> kTableConditions = {"id", "pos-ood", "app-ood", "pos-app-ood"};

namespace {
const char* kHeaderV1 =
    "label,model,kind,variant,training_seed,task,condition,world_idx,rollout,correction,success,steps,"
    "lost_track_frames,wall_s";
const char* kHeader =
    "label,model,kind,variant,training_seed,task,condition,world_idx,rollout,correction,success,steps,"
    "lost_track_frames,subgoal,kp_err0_px,kp_err_px,track_err_px,wall_s";

std::string px_field(double v) {
  if (std::isnan(v)) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}
double parse_px(const std::string& f) { return f.empty() ? NAN : std::stod(f); }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string clean(const std::string& s) {
  std::string r = s;
  for (char& c : r)
    if (c == ',' || c == '\n' || c == '\r') c = '_';
  return r;
}
}  // namespace

std::vector<CsvRow> to_rows(const std::vector<RolloutResult>& results, const std::string& label) {
  std::vector<CsvRow> rows;
  for (const RolloutResult& r : results) {
    CsvRow c;
    c.label = label;
    c.model = r.policy_path;
    c.kind = r.kind;
    c.variant = r.variant;
    c.task = r.spec.task;
    c.condition = sim::condition_name(r.spec.condition);
    c.correction = r.correction;
    c.training_seed = r.training_seed;
    c.world_idx = r.spec.world_idx;
    c.rollout = r.spec.rollout_index;
    c.steps = r.steps;
    c.lost_track_frames = r.lost_track_frames;
    c.success = r.success;
    // At the CSV's precision, so the eval's diagnostics.md equals the one --report rebuilds.
    auto stored = [](double v) { return std::isnan(v) ? v : std::round(v * 1000.0) / 1000.0; };
    c.diagnostics = true;
    c.subgoal = r.subgoal;
    c.kp_err0_px = stored(r.kp_err0_px);
    c.kp_err_px = stored(r.kp_err_px);
    c.track_err_px = stored(r.track_err_px);
    c.wall_s = r.wall_s;
    rows.push_back(c);
  }
  return rows;
}

std::string format_csv(const std::vector<CsvRow>& rows) {
  std::ostringstream o;
  o << kHeader << "\n";
  for (const CsvRow& r : rows) {
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.3f", r.wall_s);
    o << clean(r.label) << ',' << clean(r.model) << ',' << r.kind << ',' << r.variant << ','
      << (r.training_seed >= 0 ? std::to_string(r.training_seed) : std::string()) << ','
      << r.task << ',' << r.condition << ',' << r.world_idx << ',' << r.rollout << ',' << r.correction << ','
      << (r.success ? 1 : 0) << ',' << r.steps << ',' << r.lost_track_frames << ','
      << (r.diagnostics ? (r.subgoal ? "1" : "0") : "") << ','
      << px_field(r.kp_err0_px) << ',' << px_field(r.kp_err_px) << ',' << px_field(r.track_err_px) << ',' << wall
      << "\n";
  }
  return o.str();
}

std::vector<CsvRow> parse_csv(const std::string& text, const std::string& origin) {
  std::istringstream in(text);
  std::string line;
  require(static_cast<bool>(std::getline(in, line)) && (line == kHeader || line == kHeaderV1),
          origin + ": not a dpga eval CSV (header)");
  const size_t fields = line == kHeader ? 18 : 14;
  std::vector<CsvRow> rows;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const auto f = split(line, ',');
    require(f.size() == fields, origin + ":" + std::to_string(n) + ": expected " + std::to_string(fields) +
                                    " fields, got " + std::to_string(f.size()));
    CsvRow r;
    try {
      r.label = f[0];
      r.model = f[1];
      r.kind = f[2];
      r.variant = f[3];
      r.training_seed = f[4].empty() ? -1 : std::stoll(f[4]);
      r.task = f[5];
      r.condition = f[6];
      r.world_idx = std::stoi(f[7]);
      r.rollout = std::stoi(f[8]);
      r.correction = f[9];
      r.success = std::stoi(f[10]) != 0;
      r.steps = std::stoi(f[11]);
      r.lost_track_frames = std::stoi(f[12]);
      if (fields == 18 && !f[13].empty()) {  // empty subgoal: a row from the first format, merged
        r.diagnostics = true;
        r.subgoal = std::stoi(f[13]) != 0;
        r.kp_err0_px = parse_px(f[14]);
        r.kp_err_px = parse_px(f[15]);
        r.track_err_px = parse_px(f[16]);
      }
      r.wall_s = std::stod(f[fields - 1]);
    } catch (const std::exception&) {
      throw Error(origin + ":" + std::to_string(n) + ": malformed number");
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<CsvRow> read_csv(const std::string& path) {
  std::ifstream f(path);
  require(static_cast<bool>(f), "cannot read " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_csv(ss.str(), path);
}

std::vector<TableRow> summarize(const std::vector<CsvRow>& rows) {
  struct Acc {
    TableRow row;
    std::vector<std::string> models;
    std::map<std::string, std::map<std::string, std::pair<int, int>>> per;  // model -> cond -> (ok, n)
  };
  std::vector<Acc> groups;
  for (const CsvRow& r : rows) {
    Acc* g = nullptr;
    for (Acc& a : groups)
      if (a.row.label == r.label && a.row.variant == r.variant && a.row.kind == r.kind &&
          a.row.correction == r.correction)
        g = &a;
    if (!g) {
      groups.push_back({});
      g = &groups.back();
      g->row.label = r.label;
      g->row.variant = r.variant;
      g->row.kind = r.kind;
      g->row.correction = r.correction;
    }
    if (std::find(g->models.begin(), g->models.end(), r.model) == g->models.end()) g->models.push_back(r.model);
    auto& cell = g->per[r.model][r.condition];
    cell.first += r.success ? 1 : 0;
    cell.second += 1;
  }
  std::vector<TableRow> out;
  for (Acc& a : groups) {
    TableRow t = a.row;
    t.seeds = static_cast<int>(a.models.size());
    for (const std::string& c : kTableConditions) {
      std::vector<double> rates;
      int n = 0;
      for (const std::string& m : a.models) {
        auto it = a.per[m].find(c);
        if (it == a.per[m].end() || it->second.second == 0) continue;
        rates.push_back(100.0 * it->second.first / it->second.second);
        n += it->second.second;
      }
      double mean = NAN, sd = NAN;
      if (!rates.empty()) {
        mean = 0;
        for (double x : rates) mean += x;
        mean /= rates.size();
        if (rates.size() > 1) {  // one seed has no spread over seeds: NaN, printed without "±"
          sd = 0;
          for (double x : rates) sd += (x - mean) * (x - mean);
          sd = std::sqrt(sd / (rates.size() - 1));
        }
      }
      t.mean.push_back(mean);
      t.stddev.push_back(sd);
      t.rollouts.push_back(n);
    }
    out.push_back(t);
  }
  return out;
}

std::string format_table(const std::vector<TableRow>& table, const std::string& task) {
  std::ostringstream o;
  o << "Task: " << task << " (success rate %, mean ± std over training seeds)\n\n";
  o << "| Policy | Variant | Model | Correction | Seeds | ID | Pos-OOD | App-OOD | Pos+App-OOD |\n";
  o << "|---|---|---|---|---|---|---|---|---|\n";
  for (const TableRow& t : table) {
    o << "| " << t.label << " | " << t.variant << " | " << t.kind << " | " << t.correction << " | " << t.seeds << " |";
    for (size_t c = 0; c < t.mean.size(); ++c) {
      char buf[64];
      if (std::isnan(t.mean[c]))
        std::snprintf(buf, sizeof buf, " - |");
      else if (std::isnan(t.stddev[c]))
        std::snprintf(buf, sizeof buf, " %.1f (n=%d) |", t.mean[c], t.rollouts[c]);
      else
        std::snprintf(buf, sizeof buf, " %.1f ± %.1f (n=%d) |", t.mean[c], t.stddev[c], t.rollouts[c]);
      o << buf;
    }
    o << "\n";
  }
  return o.str();
}

std::string format_diagnostics(const std::vector<CsvRow>& rows) {
  struct Cell {
    int n = 0, subgoal = 0, n0 = 0, n1 = 0, nt = 0;
    double e0 = 0, e1 = 0, et = 0;
    std::map<int, std::pair<int, int>> world;  // world_idx -> (successes, rollouts)
  };
  std::vector<std::string> keys;  // first-appearance order of the table rows
  std::map<std::string, std::map<std::string, Cell>> cells;
  for (const CsvRow& r : rows) {
    if (!r.diagnostics) continue;
    const std::string key = "| " + r.label + " | " + r.variant + " | " + r.kind + " | " + r.correction + " |";
    if (!cells.count(key)) keys.push_back(key);
    Cell& c = cells[key][r.condition];
    ++c.n;
    c.subgoal += r.subgoal ? 1 : 0;
    c.world[r.world_idx].first += r.success ? 1 : 0;
    c.world[r.world_idx].second += 1;
    if (!std::isnan(r.kp_err0_px)) c.e0 += r.kp_err0_px, ++c.n0;
    if (!std::isnan(r.kp_err_px)) c.e1 += r.kp_err_px, ++c.n1;
    if (!std::isnan(r.track_err_px)) c.et += r.track_err_px, ++c.nt;
  }
  if (keys.empty()) return "";
  auto mean = [](double sum, int n) { return n ? px_field(sum / n) : std::string("-"); };
  std::ostringstream o;
  o << "Diagnostics (per rollout, averaged): subgoal = the task's first stage reached (object lifted / "
       "particles scooped); keypoint error = the model's own prediction vs the projected truth, at the first "
       "frame and over the rollout; override error = the clicked / tracked keypoints vs the truth; successes "
       "by world = successes/rollouts per world position, world_idx 0, 1, ... (docs/sim.md Conditions).\n\n";
  o << "| Policy | Variant | Model | Correction | Condition | n | subgoal % | kp err frame 0 px | kp err px | "
       "override err px | successes by world |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::vector<std::string> conditions = {"demo"};  // the demo positions too, where evaluated
  conditions.insert(conditions.end(), kTableConditions.begin(), kTableConditions.end());
  for (const std::string& key : keys)
    for (const std::string& cond : conditions) {
      auto it = cells[key].find(cond);
      if (it == cells[key].end()) continue;
      const Cell& c = it->second;
      char sub[32];
      std::snprintf(sub, sizeof sub, "%.1f", 100.0 * c.subgoal / c.n);
      std::string worlds;
      for (const auto& [w, okn] : c.world)
        worlds += (worlds.empty() ? "" : " ") + std::to_string(okn.first) + "/" + std::to_string(okn.second);
      o << key << ' ' << cond << " | " << c.n << " | " << sub << " | " << mean(c.e0, c.n0) << " | " << mean(c.e1, c.n1)
        << " | " << mean(c.et, c.nt) << " | " << worlds << " |\n";
    }
  return o.str();
}

void write_chart(const std::string& path, const std::vector<TableRow>& table, const std::string& task) {
  plot::BarChart ch;
  ch.title = "Success rate, " + task;
  ch.y_label = "success %";
  ch.categories = {"ID", "Pos-OOD", "App-OOD", "Pos+App-OOD"};
  ch.y_max = 100;
  for (const TableRow& t : table) {
    ch.series_labels.push_back(t.label + " " + t.variant + " " + t.kind + " " + t.correction);
    std::vector<double> v;
    for (double m : t.mean) v.push_back(std::isnan(m) ? 0.0 : m);
    ch.values.push_back(v);
  }
  plot::write_png(path, ch);
}

std::vector<PairedCell> compare_paired(const std::vector<RunPair>& runs) {
  require(!runs.empty(), "paired comparison: no file pairs");
  using Key = std::tuple<std::string, int, int, std::string>;  // condition, world, rollout, correction
  std::vector<PairedCell> cells;
  auto cell_of = [&](const std::string& corr, const std::string& cond) -> PairedCell& {
    for (PairedCell& c : cells)
      if (c.correction == corr && c.condition == cond) return c;
    cells.push_back({});
    cells.back().correction = corr;
    cells.back().condition = cond;
    return cells.back();
  };
  std::string task;
  for (size_t p = 0; p < runs.size(); ++p) {
    const std::string which = "paired comparison, file pair " + std::to_string(p + 1);
    auto index = [&](const std::vector<CsvRow>& rows, const char* side) {
      std::map<Key, bool> m;
      for (const CsvRow& r : rows) {
        if (task.empty()) task = r.task;
        require(r.task == task, which + ": mixes tasks " + task + " and " + r.task);
        const Key k{r.condition, r.world_idx, r.rollout, r.correction};
        require(m.emplace(k, r.success).second, which + ": " + side + " holds " + r.condition + " world " +
                                                    std::to_string(r.world_idx) + " rollout " +
                                                    std::to_string(r.rollout) + " twice (one model per file)");
      }
      return m;
    };
    const std::map<Key, bool> a = index(runs[p].first, "A"), b = index(runs[p].second, "B");
    require(a.size() == b.size(), which + ": A has " + std::to_string(a.size()) + " rollouts, B " +
                                      std::to_string(b.size()) + " (not the same evaluation)");
    for (const auto& [k, a_ok] : a) {
      auto it = b.find(k);
      require(it != b.end(), which + ": B lacks " + std::get<0>(k) + " world " + std::to_string(std::get<1>(k)) +
                                 " rollout " + std::to_string(std::get<2>(k)) + " (" + std::get<3>(k) + ")");
      PairedCell& c = cell_of(std::get<3>(k), std::get<0>(k));
      const bool b_ok = it->second;
      ++c.pairs;
      c.a_success += a_ok ? 1 : 0;
      c.b_success += b_ok ? 1 : 0;
      c.a_only += a_ok && !b_ok ? 1 : 0;
      c.b_only += b_ok && !a_ok ? 1 : 0;
    }
  }
  // Table order: correction as first seen, then the paper's condition order.
  std::vector<std::string> corrections;
  for (const PairedCell& c : cells)
    if (std::find(corrections.begin(), corrections.end(), c.correction) == corrections.end())
      corrections.push_back(c.correction);
  auto rank = [&](const PairedCell& c) {
    const size_t ci = std::find(corrections.begin(), corrections.end(), c.correction) - corrections.begin();
    const size_t k = std::find(kTableConditions.begin(), kTableConditions.end(), c.condition) - kTableConditions.begin();
    return std::make_tuple(ci, k, c.condition);  // conditions outside the table (demo) last, by name
  };
  std::stable_sort(cells.begin(), cells.end(), [&](const PairedCell& x, const PairedCell& y) { return rank(x) < rank(y); });
  return cells;
}

std::string format_paired(const std::vector<PairedCell>& cells, const std::string& a_name, const std::string& b_name) {
  std::ostringstream o;
  o << "Paired rollouts: A = " << a_name << ", B = " << b_name
    << " (same worlds, env and sampler seeds; success %, B - A in points ± the SE of the paired mean difference)\n\n";
  o << "| Correction | Condition | Pairs | A | B | B - A | A only | B only | SE if unpaired |\n";
  o << "|---|---|---|---|---|---|---|---|---|\n";
  for (const PairedCell& c : cells) {
    const double n = c.pairs, pa = c.a_success / n, pb = c.b_success / n, d = pb - pa;
    // d_i in {-1, 0, 1}: sample variance from the discordant counts
    const double sum_sq = c.a_only + c.b_only;
    const double var = n > 1 ? (sum_sq - n * d * d) / (n - 1) : NAN;
    const double se = std::sqrt(var / n), se_unpaired = std::sqrt((pa * (1 - pa) + pb * (1 - pb)) / n);
    char buf[256];
    std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.1f | %.1f | %+.1f ± %.1f | %d | %d | %.1f |\n",
                  c.correction.c_str(), c.condition.c_str(), c.pairs, 100 * pa, 100 * pb, 100 * d, 100 * se,
                  c.a_only, c.b_only, 100 * se_unpaired);
    o << buf;
  }
  return o.str();
}

}  // namespace dpga::eval
