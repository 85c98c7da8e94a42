// tcpcal-bench accuracy: its flags, then the two stages (accuracy.h).
#include "benchmarks/bench/accuracy.h"

#include <Eigen/Core>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "benchmarks/bench/subcommands.h"

namespace tcpcal::bench {

const char kDefaultPublished[] =
    "lsqr_pivot_481:-17.7799,1.1113,-156.865;"
    "lsqr_pivot_outliers_480:-17.7799,1.1113,-156.865";

bool ParsePublished(const std::string& text,
                    std::map<std::string, Eigen::Vector3d>* out,
                    std::string* error) {
  std::stringstream in(text);
  std::string entry;
  while (std::getline(in, entry, ';')) {
    if (entry.empty()) continue;
    const size_t colon = entry.find(':');
    std::vector<double> v;
    std::string why;
    if (colon == std::string::npos ||
        !flags::ParseNumberList(entry.substr(colon + 1), kXyz, &v, &why)) {
      *error = "expected STEM:X,Y,Z[;STEM:X,Y,Z...], got '" + entry + "'";
      return false;
    }
    (*out)[entry.substr(0, colon)] = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  return true;
}

Subcommand AddAccuracy(CLI::App* program) {
  struct State {
    std::string out = "bench-out";
    AccuracyOptions options;
    std::vector<double> reference_tcp;
  };
  auto s = std::make_shared<State>();
  std::string error;
  // The default; a --published replaces it as a whole.
  ParsePublished(kDefaultPublished, &s->options.published, &error);
  CLI::App* app = program->add_subcommand(
      "accuracy",
      "solve stored approach logs by every estimator, judge against truth\n\n"
      "Solves every approach log (*.csv) by every estimator (closed_form, "
      "pairwise_avg, pivot_ls, huber, cauchy, soft_l1, tukey). A folder "
      "contributes the *.csv files directly in it (those of its subfolders "
      "too with --recursive). A joint-angle log is solved with the robot "
      "model its NAME.args file names (--robot-model FILE).\n\n"
      "A log with NAME.truth.json beside it is judged against the truth: "
      "status as expected, TCP error (mm, Euclidean), error / CRLB (|e| / "
      "sqrt(trace CRLB)), chi-square e^T CRLB^-1 e (3 dof, mean 3 for an "
      "efficient estimator), whether the reported covariance covers the "
      "error (e^T C^-1 e <= 11.34, chi-square 3 dof 99%), planted outliers "
      "found / missed / extra, solve time. A log without truth gets each "
      "estimator's TCP, its distance to the estimators' consensus "
      "(component-wise median) and to a published answer where one is known "
      "(--published).\n\n"
      "Files that fail to parse are listed in the report; they do not stop "
      "the run. Writes accuracy.json (every figure, per file and per "
      "problem), accuracy.md (one row per file), "
      "accuracy_error_vs_outliers.svg and accuracy_error_vs_poses.svg (one "
      "point per file and estimator) into --out.");
  app->footer(
      "exit status: 0 when the report was written, 2 on bad usage or when it "
      "could not be written.");
  app->add_option("DIR_OR_CSV", s->options.inputs,
                  "approach logs, and folders of them")
      ->required()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  flags::AddBool(app, "--recursive", "--no-recursive,--norecursive",
                 &s->options.recursive,
                 "also read the *.csv of each folder's subfolders")
      ->group("input");
  flags::AddNumberList(app, "--reference-tcp,--reference_tcp",
                       &s->reference_tcp, kXyz,
                       "the reference tool's TCP, mm, for logs with reference "
                       "poses whose truth file does not give it")
      ->type_name("X,Y,Z")
      ->default_str("none")
      ->group("input");
  flags::AddValue(
      app, "--published",
      [s](const std::string& text, std::string* why) {
        std::map<std::string, Eigen::Vector3d> published;
        if (!ParsePublished(text, &published, why)) return false;
        s->options.published = std::move(published);
        return true;
      },
      "published TCPs (mm) to compare logs without truth with, by file "
      "stem; empty for none. The default is LSQRRecipes' published "
      "least-squares answer for its two pivot recordings",
      "STEM:X,Y,Z[;...]", kDefaultPublished)
      ->group("input");
  AddOutFlag(app, &s->out);
  flags::AddBool(app, "--per-problem,--per_problem",
                 "--no-per-problem,--noper_problem", &s->options.per_problem,
                 "every problem's figures in accuracy.json, not only each "
                 "file's")
      ->group("output");
  return {
      app, [app, s] {
        AccuracyOptions& options = s->options;
        if (s->reference_tcp.size() == 3) {
          options.reference_tcp = Eigen::Vector3d(
              s->reference_tcp[0], s->reference_tcp[1], s->reference_tcp[2]);
        }
        std::string error;
        const AccuracyRun run = MeasureAccuracy(options);
        if (!WriteReport(AccuracyReport(options, run), s->out, &error)) {
          return Failure(*app, error);
        }
        const AccuracySummary summary = Summarise(run);
        std::cerr << "accuracy: " << summary.files << " files, "
                  << summary.files_failed << " not read, " << summary.unexpected
                  << " estimator results off the expected status\n";
        return 0;
      }};
}

}  // namespace tcpcal::bench
