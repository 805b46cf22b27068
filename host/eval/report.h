#pragma once
// Evaluation reports: the CSV of every rollout, the paper-format markdown table (Table I: rows
// policy / variant / correction, columns ID, Pos-OOD, App-OOD, Pos+App-OOD as mean +- std of the
// success rate over training seeds), and a PNG bar chart. `dpga eval --report` rebuilds the table
// from CSVs, so long runs can be merged.
#include <cmath>
#include <string>
#include <vector>

#include "eval/rollout.h"

namespace dpga::eval {

struct CsvRow {
  std::string label;      // the table's "Policy" column (e.g. "DP-GA", "DP")
  std::string model;      // checkpoint / blob path (one per training seed)
  std::string kind, variant, task, condition, correction;
  int64_t training_seed = -1;  // -1 (empty field): not known, e.g. a .dpga row
  int world_idx = 0, rollout = 0, steps = 0, lost_track_frames = 0;
  bool success = false;
  bool diagnostics = false;                                    // the columns below were recorded
  bool subgoal = false;                                        // diagnostics (RolloutResult)
  double kp_err0_px = NAN, kp_err_px = NAN, track_err_px = NAN;  // NaN = not applicable / not recorded
  double wall_s = 0;
};

std::vector<CsvRow> to_rows(const std::vector<RolloutResult>& results, const std::string& label);
// Columns: label,model,kind,variant,training_seed,task,condition,world_idx,rollout,correction,
// success,steps,lost_track_frames,subgoal,kp_err0_px,kp_err_px,track_err_px,wall_s (wall_s, last,
// is the only column that varies run to run; an empty error field = not applicable).
std::string format_csv(const std::vector<CsvRow>& rows);
// Also reads the first format (without the four diagnostic columns; they read as not recorded).
std::vector<CsvRow> parse_csv(const std::string& text, const std::string& origin);  // throws
std::vector<CsvRow> read_csv(const std::string& path);

struct TableRow {
  std::string label, variant, kind, correction;
  std::vector<double> mean, stddev;  // per condition of kTableConditions, percent; NaN = none
  std::vector<int> rollouts;         // per condition
  int seeds = 0;
};
extern const std::vector<std::string> kTableConditions;  // id, pos-ood, app-ood, pos-app-ood

// Groups by (label, variant, kind, correction) in first-appearance order; per model (= training
// seed) the success rate of each condition, then mean and sample std over the models.
std::vector<TableRow> summarize(const std::vector<CsvRow>& rows);
std::string format_table(const std::vector<TableRow>& table, const std::string& task);
// Per table row and condition: the share of rollouts that reached the task's subgoal, and the
// mean first-frame / whole-rollout keypoint prediction error and override error in px (markdown).
std::string format_diagnostics(const std::vector<CsvRow>& rows);
void write_chart(const std::string& path, const std::vector<TableRow>& table, const std::string& task);

// Paired comparison of two evaluations of the same rollouts, A against B (e.g. a float checkpoint
// run with --sampler-noise target against its .dpga, same task, eval seed and rollout count).
// Each (A, B) file pair is matched on (condition, world_idx, rollout, correction); the cells pool
// the pairs of every file pair (one per training seed). Throws dpga::Error when a file pair does
// not hold the same rollouts (a key in one only, or twice in one), or mixes tasks.
struct PairedCell {
  std::string correction, condition;
  int pairs = 0, a_success = 0, b_success = 0, a_only = 0, b_only = 0;
};
using RunPair = std::pair<std::vector<CsvRow>, std::vector<CsvRow>>;
std::vector<PairedCell> compare_paired(const std::vector<RunPair>& runs);
// Markdown: per correction and condition the pairs, A %, B %, B - A in points with the standard
// error of the paired mean difference, the discordant pairs, and the SE the same difference would
// have from two independent samples of that size (what the pairing gains).
std::string format_paired(const std::vector<PairedCell>& cells, const std::string& a_name, const std::string& b_name);

}  // namespace dpga::eval
