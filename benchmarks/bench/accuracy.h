// tcpcal-bench accuracy: every approach log solved by every estimator,
// judged against its .truth.json where there is one, compared with the other
// estimators (and a published answer, where known) where there is not.
//
// Two stages: MeasureAccuracy reads and solves (accuracy_measure.cc),
// AccuracyReport writes accuracy.json, accuracy.md and the plots
// (accuracy_report.cc); RunAccuracy (accuracy.cc) parses the flags.
#ifndef TCPCAL_BENCHMARKS_BENCH_ACCURACY_H_
#define TCPCAL_BENCHMARKS_BENCH_ACCURACY_H_

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/report.h"

namespace tcpcal::bench {

struct AccuracyOptions {
  // Approach logs (*.csv) and folders of them.
  std::vector<std::string> inputs;
  // Folders: also the *.csv of their subfolders.
  bool recursive = false;
  // The reference tool's TCP (mm) for logs with reference poses whose truth
  // file does not give it.
  std::optional<Eigen::Vector3d> reference_tcp;
  // Published TCPs (mm) by file stem, for logs without truth.
  std::map<std::string, Eigen::Vector3d> published;
  // Every problem's figures in accuracy.json, not only the per-file ones.
  bool per_problem = true;
};

// LSQRRecipes' published least-squares answer for its pivot recordings
// (testing/Data/pivotCalibrationData.txt), mm, as --published text.
// lsqr_pivot_outliers_480 is another recording of the same tool, so the
// same value is its reference.
extern const char kDefaultPublished[];

// One problem (robot, tool) of a log and what every estimator made of it.
struct ProblemRun {
  std::string robot, tool;
  int poses = 0;
  std::string error;  // row errors or a conversion error: not solved
  bool has_truth = false;
  Truth truth;
  std::vector<Estimate> estimates;  // one per estimator (when solved)
  std::vector<Judgement> judgements;
};

// One log file.
struct FileRun {
  std::string name;  // the key in the report
  std::string path;
  std::string error;  // the file was not read
  std::string truth_path;
  std::string truth_error;
  bool has_truth = false;
  std::vector<ProblemRun> problems;
  std::optional<Eigen::Vector3d> published;

  bool AnySolved() const;
};

struct AccuracyRun {
  // Inputs that are neither a file nor a folder: (input, why).
  std::vector<std::pair<std::string, std::string>> missing;
  std::vector<FileRun> files;
};

// Reads and solves every log the options name. Never fails: what cannot be
// read is in the run.
AccuracyRun MeasureAccuracy(const AccuracyOptions& options);

// The counts of the report's summary (and of the subcommand's last line).
struct AccuracySummary {
  int files = 0;           // logs found, and inputs not found
  int files_failed = 0;    // not read
  int unexpected = 0;      // estimator results off the expected status
  int unsolved_files = 0;  // read, but no problem solvable
};
AccuracySummary Summarise(const AccuracyRun& run);

Report AccuracyReport(const AccuracyOptions& options, const AccuracyRun& run);

// Parses --published text, STEM:X,Y,Z[;STEM:X,Y,Z...] (mm), into *out.
// False with *error ("expected ..., got 'ENTRY'") on malformed text.
bool ParsePublished(const std::string& text,
                    std::map<std::string, Eigen::Vector3d>* out,
                    std::string* error);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_ACCURACY_H_
