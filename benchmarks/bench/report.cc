#include "benchmarks/bench/report.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <system_error>

namespace tcpcal::bench {
namespace {

bool WriteFile(const std::filesystem::path& path, const std::string& text,
               std::string* error) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    *error = "cannot write " + path.string();
    return false;
  }
  return true;
}

}  // namespace

std::string DumpJson(const Json& json) {
  return json.dump(1, ' ', /*ensure_ascii=*/false,
                   Json::error_handler_t::replace) +
         "\n";
}

bool WriteReport(const Report& report, const std::string& out_dir,
                 std::string* error) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    *error = "cannot create " + out_dir + ": " + ec.message();
    return false;
  }
  const fs::path dir(out_dir);
  std::vector<std::string> written;
  const auto write = [&](const std::string& name, const std::string& text) {
    if (!WriteFile(dir / name, text, error)) return false;
    written.push_back((dir / name).string());
    return true;
  };
  if (!write(report.subcommand + ".json", DumpJson(report.json))) return false;
  if (!write(report.subcommand + ".md", report.markdown)) return false;
  for (const auto& [name, plot] : report.plots) {
    if (!write(name, RenderSvg(plot))) return false;
  }
  for (const std::string& w : written) std::cerr << "wrote " << w << "\n";
  return true;
}

Progress::Progress(std::string label, long total)
    : label_(std::move(label)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::Update(long done) {
  const auto now = std::chrono::steady_clock::now();
  const double since_start =
      std::chrono::duration<double>(now - start_).count();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  if (since_start < 2.0 || (printed_ && since_last < 2.0)) return;
  last_ = now;
  printed_ = true;
  const double eta =
      done > 0 ? since_start * static_cast<double>(total_ - done) / done : 0.0;
  std::fprintf(stderr, "%s: %ld/%ld (%.0f%%), %.0f s elapsed, ~%.0f s left\n",
               label_.c_str(), done, total_,
               total_ > 0 ? 100.0 * done / total_ : 100.0, since_start, eta);
}

void Progress::Finish() {
  if (!printed_) return;
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
          .count();
  std::fprintf(stderr, "%s: done, %ld in %.1f s\n", label_.c_str(), total_, s);
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  if (!(in >> a >> b >> c)) return "unknown";
  return a + " " + b + " " + c;
}

}  // namespace tcpcal::bench
