// naive_closed_form: the yardstick of the CLI's speed (README,
// "Performance"). What a user would write in an afternoon to get a TCP from
// an approach log: read the CSV with the plain C++ library, stack the linear
// system of each problem, solve it with Eigen, print the TCP.
//
//   naive_closed_form LOG.csv
//
// The log's header must have robot, tool, x, y, z, qw, qx, qy, qz (mm, a
// unit quaternion w first) and may have group and role (rows whose role is
// not "tool" are skipped). Rows sharing robot and tool form one problem,
// each group its own pin. Per problem, with the unknowns [t; q_0 .. q_G-1]:
//   R_i t - q_g = -p_i   (3 rows per pose)
// stacked and solved by least squares (Householder QR). Prints one line per
// problem, "robot tool x y z" (mm, flange frame), in the file's order.
//
// Honest, not tuned: one thread, no reweighting, no covariance, no outlier
// handling, no input checks beyond what it needs to run. Deliberately not
// slow either: std::getline and std::strtod, each number parsed once.
#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Pose {
  int group = 0;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

struct Problem {
  std::string robot, tool;
  std::vector<Pose> poses;
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  return fields;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: naive_closed_form LOG.csv\n";
    return 2;
  }
  std::ifstream file(argv[1]);
  if (!file) {
    std::cerr << "naive_closed_form: cannot read " << argv[1] << "\n";
    return 2;
  }
  std::string line;
  while (std::getline(file, line) && (line.empty() || line[0] == '#')) {
  }
  const std::vector<std::string> header = Split(line);
  std::map<std::string, int> column;
  for (size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  for (const char* name :
       {"robot", "tool", "x", "y", "z", "qw", "qx", "qy", "qz"}) {
    if (!column.count(name)) {
      std::cerr << "naive_closed_form: no column " << name << "\n";
      return 2;
    }
  }
  const int group_column = column.count("group") ? column["group"] : -1;
  const int role_column = column.count("role") ? column["role"] : -1;

  std::vector<Problem> problems;
  std::map<std::pair<std::string, std::string>, size_t> index;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = Split(line);
    if (role_column >= 0 && f[role_column] != "tool") continue;
    const auto key = std::make_pair(f[column["robot"]], f[column["tool"]]);
    auto [it, added] = index.emplace(key, problems.size());
    if (added) problems.push_back({key.first, key.second, {}});
    Pose pose;
    pose.group = group_column >= 0 ? std::atoi(f[group_column].c_str()) : 0;
    pose.p = {std::strtod(f[column["x"]].c_str(), nullptr),
              std::strtod(f[column["y"]].c_str(), nullptr),
              std::strtod(f[column["z"]].c_str(), nullptr)};
    pose.q = Eigen::Quaterniond(std::strtod(f[column["qw"]].c_str(), nullptr),
                                std::strtod(f[column["qx"]].c_str(), nullptr),
                                std::strtod(f[column["qy"]].c_str(), nullptr),
                                std::strtod(f[column["qz"]].c_str(), nullptr))
                 .normalized();
    problems[it->second].poses.push_back(pose);
  }

  for (const Problem& problem : problems) {
    std::map<int, int> pin;  // group -> its pin's index among the unknowns
    for (const Pose& pose : problem.poses) pin.emplace(pose.group, pin.size());
    const int m = static_cast<int>(problem.poses.size());
    const int n = 3 + 3 * static_cast<int>(pin.size());
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3 * m, n);
    Eigen::VectorXd b(3 * m);
    for (int i = 0; i < m; ++i) {
      const Pose& pose = problem.poses[i];
      a.block<3, 3>(3 * i, 0) = pose.q.toRotationMatrix();
      a.block<3, 3>(3 * i, 3 + 3 * pin[pose.group]) =
          -Eigen::Matrix3d::Identity();
      b.segment<3>(3 * i) = -pose.p;
    }
    const Eigen::VectorXd x = a.householderQr().solve(b);
    std::printf("%s %s %.4f %.4f %.4f\n", problem.robot.c_str(),
                problem.tool.c_str(), x[0], x[1], x[2]);
  }
  return 0;
}
