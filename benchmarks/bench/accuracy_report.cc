// The report stage of `tcpcal-bench accuracy` (accuracy.h): accuracy.json
// (every figure, per file and per problem), accuracy.md (an overview, one
// section per log, one row per log that could not be solved or read) and
// two plots, one point per dataset and estimator.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>

#include "benchmarks/bench/accuracy.h"
#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/table.h"

namespace tcpcal::bench {
namespace {

// Millimetres in the tables: 0.1 µm, finer than any touch.
const NumberFormat kMm = Fixed(4);
// Ratios (error / CRLB, chi-square).
const NumberFormat kRatio = Fixed(2);
// Solve times, µs.
const NumberFormat kMicroseconds = Fixed(1);

Json Vec(const Eigen::Vector3d& v) { return Numbers({v.x(), v.y(), v.z()}); }

std::string TcpText(const Eigen::Vector3d& v) {
  return "(" + FormatNumber(v.x(), kMm) + ", " + FormatNumber(v.y(), kMm) +
         ", " + FormatNumber(v.z(), kMm) + ")";
}

// Component-wise median of the OK estimates.
std::optional<Eigen::Vector3d> Consensus(const ProblemRun& p) {
  std::vector<double> c[3];
  for (const Estimate& e : p.estimates) {
    if (e.status != SolveStatus::kOk) continue;
    for (int k = 0; k < 3; ++k) c[k].push_back(e.tcp(k));
  }
  if (c[0].empty()) return std::nullopt;
  Eigen::Vector3d m;
  for (int k = 0; k < 3; ++k) {
    std::sort(c[k].begin(), c[k].end());
    const size_t n = c[k].size();
    m(k) = n % 2 ? c[k][n / 2] : 0.5 * (c[k][n / 2 - 1] + c[k][n / 2]);
  }
  return m;
}

// One estimator's figures over a file's solved problems.
struct Aggregate {
  int solved = 0, applicable = 0, ok = 0, expected = 0, judged = 0;
  double sum_error2 = 0, sum_crlb = 0, max_error = kNan;
  double sum_error2_crlb = 0;  // over problems with a CRLB
  int crlb_count = 0;
  double sum_chi2 = 0, max_chi2 = kNan;
  int with_cov = 0, covered = 0;
  int planted = 0, found = 0, missed = 0, extra = 0, flagged = 0;
  double seconds = 0;
  // No truth: distance to the consensus and to the published answer.
  double sum_delta2 = 0;
  int delta_count = 0;
  double published_delta = kNan;
  Eigen::Vector3d single_tcp = Eigen::Vector3d::Constant(kNan);
  // The tool frame (truth with a rotation, frame OK).
  int frames = 0, frames_expected = 0, rotation_count = 0;
  double sum_rotation2 = 0, sum_rotation2_crlb = 0, sum_rotation_crlb = 0;
  int rotation_crlb_count = 0;

  double RotationRmsDeg() const {
    return rotation_count > 0 ? std::sqrt(sum_rotation2 / rotation_count)
                              : kNan;
  }
  double RotationOverCrlb() const {
    return rotation_crlb_count > 0
               ? std::sqrt(sum_rotation2_crlb / sum_rotation_crlb)
               : kNan;
  }

  double RmsError() const {
    return judged > 0 ? std::sqrt(sum_error2 / judged) : kNan;
  }
  double ErrorOverCrlb() const {
    return crlb_count > 0 ? std::sqrt(sum_error2_crlb / sum_crlb) : kNan;
  }
  double MeanChi2() const {
    return crlb_count > 0 ? sum_chi2 / crlb_count : kNan;
  }
  double DeltaConsensus() const {
    return delta_count > 0 ? std::sqrt(sum_delta2 / delta_count) : kNan;
  }
};

void Max(double* m, double v) {
  if (std::isfinite(v) && !(*m >= v)) *m = v;
}

Aggregate Aggregated(const FileRun& f, size_t k) {
  Aggregate a;
  for (const ProblemRun& p : f.problems) {
    if (p.estimates.empty()) continue;
    const Estimate& e = p.estimates[k];
    ++a.solved;
    a.applicable += e.applicable;
    a.ok += e.status == SolveStatus::kOk;
    a.seconds += e.seconds;
    a.flagged += static_cast<int>(e.outliers.size());
    if (p.has_truth) {
      const Judgement& j = p.judgements[k];
      a.expected += j.as_expected;
      a.planted += static_cast<int>(p.truth.outliers.size());
      a.found += j.outliers_found;
      a.missed += j.outliers_missed;
      a.extra += j.outliers_extra;
      if (p.truth.has_rotation && e.has_frame) {
        ++a.frames;
        a.frames_expected += j.frame_as_expected;
        if (std::isfinite(j.rotation_error_deg)) {
          ++a.rotation_count;
          a.sum_rotation2 += j.rotation_error_deg * j.rotation_error_deg;
          if (std::isfinite(j.rotation_over_crlb)) {
            const double rad = j.rotation_error_deg * M_PI / 180.0;
            ++a.rotation_crlb_count;
            a.sum_rotation2_crlb += rad * rad;
            a.sum_rotation_crlb += p.truth.crlb_rotation.trace();
          }
        }
      }
      if (std::isfinite(j.error_mm)) {
        ++a.judged;
        a.sum_error2 += j.error_mm * j.error_mm;
        Max(&a.max_error, j.error_mm);
        if (std::isfinite(j.chi2_crlb)) {
          ++a.crlb_count;
          a.sum_error2_crlb += j.error_mm * j.error_mm;
          a.sum_crlb += p.truth.crlb.trace();
          a.sum_chi2 += j.chi2_crlb;
          Max(&a.max_chi2, j.chi2_crlb);
        }
        if (std::isfinite(j.chi2_reported)) {
          ++a.with_cov;
          a.covered += j.covered;
        }
      }
    } else if (e.status == SolveStatus::kOk) {
      const std::optional<Eigen::Vector3d> c = Consensus(p);
      if (c) {
        a.sum_delta2 += (e.tcp - *c).squaredNorm();
        ++a.delta_count;
      }
    }
  }
  if (f.problems.size() == 1 && !f.problems[0].estimates.empty()) {
    const Estimate& e = f.problems[0].estimates[k];
    if (e.status == SolveStatus::kOk) {
      a.single_tcp = e.tcp;
      if (f.published) a.published_delta = (e.tcp - *f.published).norm();
    }
  }
  return a;
}

// Problems with truth whose estimator k applies, and of them how many were
// off the expected status.
int Unexpected(const FileRun& f, size_t k) {
  int applicable_with_truth = 0, expected = 0;
  for (const ProblemRun& p : f.problems) {
    if (p.estimates.empty()) continue;
    if (p.has_truth) expected += p.judgements[k].as_expected;
    applicable_with_truth += p.has_truth && p.estimates[k].applicable;
  }
  return applicable_with_truth - std::min(expected, applicable_with_truth);
}

Json ProblemJson(const ProblemRun& p, size_t k) {
  const Estimate& e = p.estimates[k];
  Json j = Json::object();
  j["robot"] = p.robot;
  j["tool"] = p.tool;
  j["poses"] = p.poses;
  j["applicable"] = e.applicable;
  j["status"] = ToString(e.status);
  if (e.status != SolveStatus::kOk) j["message"] = e.message;
  j["tcp"] = e.status == SolveStatus::kOk ? Vec(e.tcp) : Json();
  j["reported_rms_mm"] =
      e.has_covariance ? std::sqrt(e.covariance.trace()) : kNan;
  j["outliers_flagged"] = static_cast<int>(e.outliers.size());
  j["seconds"] = e.seconds;
  if (p.has_truth) {
    const Judgement& jd = p.judgements[k];
    j["expected_status"] = p.truth.expect_status;
    j["as_expected"] = jd.as_expected;
    j["error_mm"] = jd.error_mm;
    j["crlb_rms_mm"] =
        p.truth.has_crlb ? std::sqrt(p.truth.crlb.trace()) : kNan;
    j["error_over_crlb"] = jd.error_over_crlb;
    j["chi2_crlb"] = jd.chi2_crlb;
    j["chi2_reported"] = jd.chi2_reported;
    j["covered_99"] = jd.covered;
    j["outliers_planted"] = static_cast<int>(p.truth.outliers.size());
    j["outliers_found"] = jd.outliers_found;
    j["outliers_missed"] = jd.outliers_missed;
    j["outliers_extra"] = jd.outliers_extra;
    if (p.truth.has_rotation) {
      j["expected_frame_status"] = p.truth.expect_frame_status;
      j["frame_status"] = e.has_frame ? ToString(e.frame_status) : "absent";
      j["rotation_error_deg"] = jd.rotation_error_deg;
      j["rotation_over_crlb"] = jd.rotation_over_crlb;
      j["rotation_chi2_crlb"] = jd.rotation_chi2_crlb;
    }
  } else {
    const std::optional<Eigen::Vector3d> c = Consensus(p);
    j["delta_consensus_mm"] =
        c && e.status == SolveStatus::kOk ? (e.tcp - *c).norm() : kNan;
  }
  return j;
}

std::string Ratio(int a, int b) {
  return std::to_string(a) + "/" + std::to_string(b);
}

// What a file holds, over its problems.
struct FileFacts {
  int poses = 0, problems_with_truth = 0, planted = 0, truth_poses = 0;
  double crlb2 = 0;
  int crlb_n = 0;
  std::vector<std::string> problem_errors;  // "robot/tool: why"

  double CrlbRms() const {
    return crlb_n > 0 ? std::sqrt(crlb2 / crlb_n) : kNan;
  }
};

FileFacts Facts(const FileRun& f) {
  FileFacts facts;
  for (const ProblemRun& p : f.problems) {
    facts.poses += p.poses;
    if (!p.error.empty()) {
      facts.problem_errors.push_back(p.robot + "/" + p.tool + ": " + p.error);
    }
    if (p.has_truth) {
      ++facts.problems_with_truth;
      facts.planted += static_cast<int>(p.truth.outliers.size());
      facts.truth_poses += p.poses;
      if (p.truth.has_crlb) {
        facts.crlb2 += p.truth.crlb.trace();
        ++facts.crlb_n;
      }
    }
  }
  return facts;
}

// The two plots: per estimator, error/CRLB of each file with truth against
// its planted outlier fraction and its mean pose count. The files are not a
// series, so each is a point (markers only, the estimators side by side).
void AddPlots(const AccuracyRun& run, Report* report) {
  const std::vector<Estimator>& estimators = AllEstimators();
  Plot by_outliers;
  by_outliers.title = "Stored datasets: TCP error over the Cramer-Rao bound";
  by_outliers.x_label = "planted outlier fraction of the dataset";
  by_outliers.y_label = "error / CRLB (rms over the file's problems)";
  by_outliers.log_y = true;
  by_outliers.dodge_px = 24;
  by_outliers.reference_lines.push_back({1.0, "error = bound"});
  Plot by_poses = by_outliers;
  by_poses.x_label = "poses per problem (file mean)";
  by_poses.log_x = true;
  for (size_t k = 0; k < estimators.size(); ++k) {
    PlotSeries outliers_series, poses_series;
    outliers_series.name = poses_series.name = estimators[k].name;
    outliers_series.lines = poses_series.lines = false;
    for (const FileRun& f : run.files) {
      if (!f.error.empty()) continue;
      const double ratio = Aggregated(f, k).ErrorOverCrlb();
      if (!std::isfinite(ratio)) continue;
      int planted = 0, poses = 0, n = 0;
      for (const ProblemRun& p : f.problems) {
        if (!p.has_truth) continue;
        planted += static_cast<int>(p.truth.outliers.size());
        poses += p.poses;
        ++n;
      }
      outliers_series.x.push_back(
          poses > 0 ? static_cast<double>(planted) / poses : 0.0);
      outliers_series.y.push_back(ratio);
      poses_series.x.push_back(n > 0 ? static_cast<double>(poses) / n : 0.0);
      poses_series.y.push_back(ratio);
    }
    by_outliers.series.push_back(outliers_series);
    by_poses.series.push_back(poses_series);
  }
  report->plots.emplace_back("accuracy_error_vs_outliers.svg", by_outliers);
  report->plots.emplace_back("accuracy_error_vs_poses.svg", by_poses);
}

// accuracy.md's sections, filled file by file.
struct Sections {
  Sections() {
    std::vector<Table::Column> columns = {{"log"}};
    for (const Estimator& e : AllEstimators())
      columns.push_back({e.name, kRatio});
    overview_truth = std::make_unique<Table>(columns);
    for (size_t k = 1; k < columns.size(); ++k) columns[k].format = kMm;
    overview_published = std::make_unique<Table>(columns);
  }

  // Overview: error / CRLB (logs with truth), distance to the published TCP
  // (logs without).
  std::unique_ptr<Table> overview_truth, overview_published;
  std::string with_truth, without_truth;  // a section per log
  Table unsolved{{{"file"}, {"problems"}, {"first problem's error"}}};
  Table failed{{{"file"}, {"why"}}};
};

// The status cell of estimator k for file f of n problems: the status of a
// single problem, or how many were OK.
std::string StatusText(const FileRun& f, size_t k, const Aggregate& a) {
  const int n = static_cast<int>(f.problems.size());
  if (n == 1 && !f.problems[0].estimates.empty()) {
    const Estimate& e = f.problems[0].estimates[k];
    return e.applicable ? ToString(e.status) : "n/a";
  }
  return Ratio(a.ok, n) + " OK";
}

// Estimator k on file f: its figures into *e, its row into *table, its
// overview cell into *overview.
void AddEstimator(const FileRun& f, const FileFacts& facts, size_t k,
                  const AccuracyOptions& options, Json* e, Table* table,
                  std::vector<Table::Cell>* overview) {
  const Aggregate a = Aggregated(f, k);
  const int n = static_cast<int>(f.problems.size());
  const std::string name = AllEstimators()[k].name;
  const std::string status = StatusText(f, k, a);
  const double time_us = 1e6 * a.seconds;
  Json& j = *e;
  j["problems_solved"] = a.solved;
  j["applicable"] = a.applicable;
  j["status_ok"] = a.ok;
  j["seconds_total"] = a.seconds;
  j["seconds_mean"] = a.solved > 0 ? a.seconds / a.solved : kNan;
  j["outliers_flagged"] = a.flagged;
  if (facts.problems_with_truth > 0) {
    j["as_expected"] = a.expected;
    j["rms_error_mm"] = a.RmsError();
    j["max_error_mm"] = a.max_error;
    j["error_over_crlb"] = a.ErrorOverCrlb();
    j["chi2_crlb_mean"] = a.MeanChi2();
    j["chi2_crlb_max"] = a.max_chi2;
    j["covered_99"] = a.covered;
    j["with_covariance"] = a.with_cov;
    j["outliers_planted"] = a.planted;
    j["outliers_found"] = a.found;
    j["outliers_missed"] = a.missed;
    j["outliers_extra"] = a.extra;
    if (a.frames > 0) {
      j["frames"] = a.frames;
      j["frame_as_expected"] = a.frames_expected;
      j["rotation_rms_deg"] = a.RotationRmsDeg();
      j["rotation_error_over_crlb"] = a.RotationOverCrlb();
    }
    const bool na = a.applicable == 0;
    table->AddRow({name, status,
                   na ? "n/a" : Ratio(a.expected, facts.problems_with_truth),
                   a.RmsError(), a.ErrorOverCrlb(), a.MeanChi2(),
                   a.with_cov > 0 ? Ratio(a.covered, a.with_cov) : "–",
                   na ? "–"
                      : std::to_string(a.found) + "/" +
                            std::to_string(a.missed) + "/" +
                            std::to_string(a.extra),
                   time_us});
    // Overview: error/CRLB, or the status where there is none.
    if (na) {
      overview->push_back("n/a");
    } else {
      const std::string off =
          a.expected < facts.problems_with_truth
              ? " ✗ (" + Ratio(a.expected, facts.problems_with_truth) +
                    " as expected)"
              : "";
      if (std::isfinite(a.ErrorOverCrlb())) {
        overview->push_back(Table::Cell(a.ErrorOverCrlb(), off));
      } else {
        overview->push_back(status + off);
      }
    }
  } else {
    j["delta_consensus_rms_mm"] = a.DeltaConsensus();
    if (n == 1) j["tcp"] = Vec(a.single_tcp);
    if (f.published) j["delta_published_mm"] = a.published_delta;
    const std::string tcp =
        n == 1 && std::isfinite(a.single_tcp.x()) ? TcpText(a.single_tcp) : "–";
    if (f.published) {
      table->AddRow({name, status, tcp, a.DeltaConsensus(), a.published_delta,
                     a.flagged, time_us});
      overview->push_back(a.published_delta);
    } else {
      table->AddRow(
          {name, status, tcp, a.DeltaConsensus(), a.flagged, time_us});
    }
  }
  if (options.per_problem) {
    Json list = Json::array();
    for (const ProblemRun& p : f.problems) {
      if (!p.estimates.empty()) list.push_back(ProblemJson(p, k));
    }
    j["per_problem"] = list;
  }
}

// The table of one log's section.
Table FileTable(const FileRun& f, const FileFacts& facts) {
  if (facts.problems_with_truth > 0) {
    return Table({{"estimator"},
                  {"status"},
                  {"as expected"},
                  {"error mm", kMm},
                  {"error/CRLB", kRatio},
                  {"χ² vs CRLB", kRatio},
                  {"covered 99%"},
                  {"outliers found/missed/extra"},
                  {"time µs", kMicroseconds}});
  }
  std::vector<Table::Column> columns = {
      {"estimator"}, {"status"}, {"TCP mm"}, {"Δ consensus mm", kMm}};
  if (f.published) columns.push_back({"Δ published mm", kMm});
  columns.push_back({"outliers flagged"});
  columns.push_back({"time µs", kMicroseconds});
  return Table(columns);
}

// One log that was read: its entry of accuracy.json and its part of
// accuracy.md. A log of which no problem could be solved is one row of its
// own table, however many problems it holds (accuracy.json lists each
// problem's error).
void AddFile(const FileRun& f, const AccuracyOptions& options, Json* d,
             Sections* md) {
  const FileFacts facts = Facts(f);
  const int n = static_cast<int>(f.problems.size());
  const bool truth_table = facts.problems_with_truth > 0;
  (*d)["problems"] = n;
  (*d)["poses"] = facts.poses;
  (*d)["has_truth"] = truth_table;
  (*d)["problems_with_truth"] = facts.problems_with_truth;
  (*d)["planted_outlier_fraction"] =
      facts.truth_poses > 0
          ? static_cast<double>(facts.planted) / facts.truth_poses
          : kNan;
  (*d)["crlb_rms_mm"] = facts.CrlbRms();
  if (f.published) (*d)["published_tcp"] = Vec(*f.published);
  if (!facts.problem_errors.empty()) {
    (*d)["problem_errors"] = facts.problem_errors;
  }
  Json& per_estimator = (*d)["estimators"];
  per_estimator = Json::object();
  Table table = FileTable(f, facts);
  std::vector<Table::Cell> overview = {Code(f.name)};
  for (size_t k = 0; k < AllEstimators().size(); ++k) {
    AddEstimator(f, facts, k, options, &per_estimator[AllEstimators()[k].name],
                 &table, &overview);
  }
  if (!f.AnySolved()) {
    md->unsolved.AddRow({Code(f.name), n,
                         facts.problem_errors.empty()
                             ? std::string("–")
                             : facts.problem_errors.front()});
    return;
  }
  if (truth_table) md->overview_truth->AddRow(overview);
  if (!truth_table && f.published) md->overview_published->AddRow(overview);
  std::string heading = "### " + Code(f.name) + ": " +
                        FormatNumber(n, Fixed(0)) +
                        (n == 1 ? " problem, " : " problems, ") +
                        FormatNumber(facts.poses, Fixed(0)) + " poses";
  if (truth_table) {
    heading += ", CRLB " + FormatNumber(facts.CrlbRms(), kMm) + " mm rms, " +
               std::to_string(facts.planted) + " planted outliers";
  }
  if (f.published) {
    heading += ", published TCP " + TcpText(*f.published) + " mm";
  }
  std::string note;
  if (!facts.problem_errors.empty()) {
    note = "\n" + std::to_string(facts.problem_errors.size()) +
           " problem(s) not solved, e.g. " +
           MdCell(facts.problem_errors.front()) + "\n";
  }
  if (!f.truth_error.empty()) {
    note += "\nTruth file ignored: " + MdCell(f.truth_error) + "\n";
  }
  // The tool frame's figures, per estimator that computes one.
  for (size_t k = 0; k < AllEstimators().size(); ++k) {
    const Aggregate a = Aggregated(f, k);
    if (a.frames == 0) continue;
    note += "\nTool frame, " + Code(AllEstimators()[k].name) +
            ": frame status " + Ratio(a.frames_expected, a.frames) +
            " as expected";
    if (a.rotation_count > 0) {
      note += ", rotation error " + FormatNumber(a.RotationRmsDeg(), Fixed(4)) +
              " deg RMS = " + FormatNumber(a.RotationOverCrlb(), Fixed(2)) +
              " x CRLB";
    }
    note += "\n";
  }
  (truth_table ? md->with_truth : md->without_truth) +=
      heading + "\n\n" + table.Markdown() + note + "\n";
}

}  // namespace

AccuracySummary Summarise(const AccuracyRun& run) {
  AccuracySummary s;
  s.files = static_cast<int>(run.files.size() + run.missing.size());
  s.files_failed = static_cast<int>(run.missing.size());
  for (const FileRun& f : run.files) {
    if (!f.error.empty()) {
      ++s.files_failed;
      continue;
    }
    for (size_t k = 0; k < AllEstimators().size(); ++k) {
      s.unexpected += Unexpected(f, k);
    }
    s.unsolved_files += !f.AnySolved();
  }
  return s;
}

Report AccuracyReport(const AccuracyOptions& options, const AccuracyRun& run) {
  const std::vector<Estimator>& estimators = AllEstimators();
  Report report;
  report.subcommand = "accuracy";
  Json& j = report.json;
  j["subcommand"] = "accuracy";
  j["inputs"] = options.inputs;
  j["recursive"] = options.recursive;
  j["estimators"] = Json::array();
  for (const Estimator& e : estimators) {
    Json item = Json::object();
    item["name"] = e.name;
    item["description"] = e.description;
    j["estimators"].push_back(item);
  }
  j["definitions"] = Json::object();
  j["definitions"]["error_mm"] = "Euclidean distance of the TCP to the truth";
  j["definitions"]["error_over_crlb"] =
      "|e| / sqrt(trace CRLB); per file sqrt(sum |e|^2 / sum trace CRLB)";
  j["definitions"]["chi2_crlb"] =
      "e^T CRLB^-1 e (3 dof; mean 3 for an efficient estimator); per file "
      "the mean";
  j["definitions"]["covered_99"] =
      "e^T C_reported^-1 e <= 11.345 (chi-square 3 dof, 99%)";
  j["definitions"]["delta_consensus_mm"] =
      "distance to the component-wise median of the OK estimators' TCPs";
  Json& datasets = j["datasets"];
  datasets = Json::object();

  Sections sections;
  for (const auto& [path, why] : run.missing) {
    Json d = Json::object();
    d["path"] = path;
    d["error"] = why;
    datasets[path] = d;
    sections.failed.AddRow({Code(path), why});
  }
  for (const FileRun& f : run.files) {
    Json d = Json::object();
    d["path"] = f.path;
    if (!f.truth_path.empty()) d["truth_path"] = f.truth_path;
    if (!f.truth_error.empty()) d["truth_error"] = f.truth_error;
    if (!f.error.empty()) {
      d["error"] = f.error;
      sections.failed.AddRow({Code(f.name), f.error});
    } else {
      AddFile(f, options, &d, &sections);
    }
    datasets[f.name] = d;
  }
  const AccuracySummary summary = Summarise(run);
  j["summary"] = Json::object();
  j["summary"]["files"] = summary.files;
  j["summary"]["files_failed"] = summary.files_failed;
  j["summary"]["unexpected_status"] = summary.unexpected;
  j["summary"]["files_without_solvable_problem"] = summary.unsolved_files;

  AddPlots(run, &report);

  std::string& md = report.markdown;
  md += "# tcpcal-bench accuracy\n\nInputs:";
  for (const std::string& in : options.inputs) md += " " + Code(in);
  md += options.recursive ? " (recursive)\n\n" : "\n\n";
  md += "Estimators:\n\n";
  for (const Estimator& e : estimators) {
    md += "- " + Code(e.name) + ": " + e.description + "\n";
  }
  md +=
      "\nColumns: *error* is the Euclidean TCP error (mm; RMS over the "
      "file's problems); *error/CRLB* is |e| / sqrt(trace CRLB) (per file "
      "sqrt(Σ|e|² / Σ trace CRLB)); *χ² vs CRLB* is eᵀ CRLB⁻¹ e (mean over "
      "problems; 3 for an efficient estimator); *covered 99%* counts "
      "problems whose reported covariance covers the error (eᵀC⁻¹e ≤ 11.34); "
      "*outliers* are planted ones found / missed / clean poses flagged; "
      "*time* is the total solve time of one cold run (parsing excluded; "
      "see `tcpcal-bench speed` for repeated timings). *n/a*: the "
      "estimator does not apply to the method (the pairwise form to base-tool "
      "data).\n\n";
  md += "## Overview\n\n";
  if (!sections.overview_truth->empty()) {
    md +=
        "Error / CRLB per log with truth (the status where there is no "
        "error to measure; ✗ marks results off the expected status):\n\n" +
        sections.overview_truth->Markdown() + "\n";
  }
  if (!sections.overview_published->empty()) {
    md += "Distance (mm) to the published TCP, logs without truth:\n\n" +
          sections.overview_published->Markdown() + "\n";
  }
  md += "## Logs with truth\n\n" +
        (sections.with_truth.empty() ? "None.\n\n" : sections.with_truth);
  md +=
      "## Logs without truth\n\nΔ consensus: distance to the component-wise "
      "median of the OK estimators' TCPs (RMS over problems).\n\n" +
      (sections.without_truth.empty() ? "None.\n\n" : sections.without_truth);
  md +=
      "## Logs read, no problem solvable\n\nEvery problem of these logs has "
      "malformed rows or cannot be converted; one row per log, with the "
      "reader's message for its first problem (accuracy.json, "
      "`problem_errors`, has every problem's).\n\n";
  md += sections.unsolved.empty() ? "None.\n\n"
                                  : sections.unsolved.Markdown() + "\n";
  md += "## Files not read\n\n";
  md +=
      sections.failed.empty() ? "None.\n\n" : sections.failed.Markdown() + "\n";
  md +=
      "## Plots\n\nOne point per log and estimator (the logs are not a "
      "series; the estimators are side by side at each log's "
      "x).\n\n![error vs outlier fraction](accuracy_error_vs_outliers."
      "svg)\n\n![error vs poses](accuracy_error_vs_poses.svg)\n";
  return report;
}

}  // namespace tcpcal::bench
