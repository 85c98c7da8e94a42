// tcpcal's command line (cli/commands.h): what each command's flags parse
// into, which commands need tcpcal-server, and --server's default port.
#include "cli/commands.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "cli/helpers.h"

namespace tcpcal::cli {
namespace {

TEST(WithDefaultPort, AddsTheServersPortWhenNoneIsGiven) {
  EXPECT_EQ(WithDefaultPort("localhost"), "localhost:50051");
  EXPECT_EQ(WithDefaultPort("cell7.plant.example"),
            "cell7.plant.example:50051");
  EXPECT_EQ(WithDefaultPort("10.0.0.5"), "10.0.0.5:50051");
  EXPECT_EQ(WithDefaultPort("[::1]"), "[::1]:50051");
  EXPECT_EQ(WithDefaultPort("::1"), "[::1]:50051");
  EXPECT_EQ(WithDefaultPort("localhost:7000"), "localhost:7000");
  EXPECT_EQ(WithDefaultPort("[::1]:7000"), "[::1]:7000");
  EXPECT_EQ(WithDefaultPort("dns:///cell7:7000"), "dns:///cell7:7000");
  EXPECT_EQ(WithDefaultPort("ipv4:127.0.0.1:1,127.0.0.1:2"),
            "ipv4:127.0.0.1:1,127.0.0.1:2");
  EXPECT_EQ(WithDefaultPort("unix:/run/tcpcal.sock"), "unix:/run/tcpcal.sock");
  EXPECT_EQ(WithDefaultPort(""), "");
}

TEST(HelperTunables, MallocSettingsForAShortProcessUnlessTheCallerSetsThem) {
  const std::string ours =
      "glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=33554432:"
      "glibc.malloc.trim_threshold=1073741824";
  EXPECT_EQ(HelperTunables(nullptr), ours);
  EXPECT_EQ(HelperTunables(""), ours);
  EXPECT_EQ(HelperTunables("glibc.malloc.hugetlb=0"),
            "glibc.malloc.hugetlb=0:glibc.malloc.mmap_threshold=33554432:"
            "glibc.malloc.trim_threshold=1073741824");
  EXPECT_EQ(HelperTunables("glibc.malloc.arena_max=1:glibc.malloc.trim_"
                           "threshold=5"),
            "glibc.malloc.arena_max=1:glibc.malloc.trim_threshold=5:"
            "glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=33554432");
}

struct Parsed {
  std::optional<int> done;
  std::string out, err;
};

Parsed Parse(CommandLine& command_line, const std::vector<std::string>& args) {
  std::ostringstream out, err;
  Parsed parsed;
  parsed.done = command_line.Parse(args, out, err);
  parsed.out = out.str();
  parsed.err = err.str();
  return parsed;
}

TEST(CommandLine, SolveFlagsAndTheirDefaults) {
  CommandLine c;
  ASSERT_FALSE(Parse(c, {"solve", "a.csv"}).done);
  EXPECT_EQ(c.command(), Command::kSolve);
  EXPECT_FALSE(c.remote());
  EXPECT_EQ(c.solve().files, std::vector<std::string>{"a.csv"});
  EXPECT_EQ(c.solve().loss, Loss::kDefault);
  EXPECT_EQ(c.solve().formulation, Formulation::kDefault);
  EXPECT_FALSE(c.solve().json);
  EXPECT_EQ(c.solve().server, "");

  CommandLine d;
  const Parsed p =
      Parse(d, {"solve", "--loss", "soft-l1", "--formulation=pairwise",
                "--sigma", "0.05", "--reference-tcp", "0,0,250,0.1", "--format",
                "json", "--server", "cell7", "--save", "--note", "new tip",
                "--threads", "3", "a.csv", "b.csv"});
  ASSERT_FALSE(p.done) << p.err;
  EXPECT_TRUE(d.remote());
  EXPECT_EQ(d.solve().loss, Loss::kSoftL1);
  EXPECT_EQ(d.solve().formulation, Formulation::kPairwise);
  EXPECT_EQ(d.solve().sigma_mm, 0.05);
  EXPECT_EQ(d.solve().reference_tcp, (std::vector<double>{0, 0, 250, 0.1}));
  EXPECT_TRUE(d.solve().json);
  EXPECT_EQ(d.solve().server, "cell7:50051");
  EXPECT_TRUE(d.solve().save);
  EXPECT_EQ(d.solve().note, "new tip");
  EXPECT_EQ(d.solve().threads, 3);
  EXPECT_EQ(d.solve().files, (std::vector<std::string>{"a.csv", "b.csv"}));
}

TEST(CommandLine, SolveRefusesCombinationsThatMakeNoSense) {
  for (const auto& [args, message] :
       std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"solve"}, "no FILE given"},
           {{"solve", "--save", "a.csv"}, "give --server"},
           {{"solve", "--note", "x", "a.csv"}, "need --server"},
           {{"solve", "--pin", "1,2,3", "--reference-tcp", "1,2,3", "a.csv"},
            "two different methods"},
           {{"solve", "--robot-model-name", "ur5e", "a.csv"}, "give --server"},
           {{"solve", "--base-link", "b", "a.csv"}, "--robot-model FILE"},
           {{"solve", "--cad-tcp", "1,2,3,-1"}, "SIGMA must be >= 0"},
       }) {
    CommandLine c;
    const Parsed p = Parse(c, args);
    EXPECT_EQ(p.done, 2) << message;
    EXPECT_EQ(p.err.find("tcpcal solve: "), 0u) << p.err;
    EXPECT_NE(p.err.find(message), std::string::npos) << p.err;
  }
  CommandLine c;
  EXPECT_FALSE(Parse(c, {"solve", "--cad-tcp", "1,2,3"}).done);
}

TEST(CommandLine, LibraryCommandsTakeTheirOperandsAndTheSharedFlags) {
  CommandLine c;
  Parsed p = Parse(c, {"tools", "delete", "r1", "--note", "worn", "gripper",
                       "--server", "cell7:7000", "--format", "json"});
  ASSERT_FALSE(p.done) << p.err;
  EXPECT_EQ(c.command(), Command::kToolsDelete);
  EXPECT_TRUE(c.remote());
  EXPECT_EQ(c.library().robot, "r1");
  EXPECT_EQ(c.library().tool, "gripper");
  EXPECT_EQ(c.library().note, "worn");
  EXPECT_EQ(c.library().server, "cell7:7000");
  EXPECT_TRUE(c.library().json);
  EXPECT_EQ(c.library().timeout_s, 30.0);

  CommandLine d;
  p = Parse(d, {"tools", "--server", "cell8", "list"});
  ASSERT_FALSE(p.done) << p.err;
  EXPECT_EQ(d.command(), Command::kToolsList);
  EXPECT_EQ(d.library().server, "cell8:50051");
  EXPECT_EQ(d.library().robot, "");

  CommandLine e;
  p = Parse(
      e, {"models", "save", "ur5e", "ur5e.dh.json", "--flange-link", "tool0"});
  ASSERT_FALSE(p.done) << p.err;
  EXPECT_EQ(e.command(), Command::kModelsSave);
  EXPECT_EQ(e.library().name, "ur5e");
  EXPECT_EQ(e.library().file, "ur5e.dh.json");
  EXPECT_EQ(e.library().flange_link, "tool0");
  EXPECT_EQ(e.library().server, "127.0.0.1:50051");

  // A flag of another subcommand is not taken.
  CommandLine f;
  p = Parse(f, {"tools", "list", "--note", "x"});
  EXPECT_EQ(p.done, 2);
  EXPECT_NE(p.err.find("unknown option --note"), std::string::npos) << p.err;
}

TEST(CommandLine, HelpAndVersionEndTheRun) {
  CommandLine c;
  Parsed p = Parse(c, {"--version"});
  EXPECT_EQ(p.done, 0);
  EXPECT_EQ(p.out, "tcpcal 0.1.0\n");
  EXPECT_EQ(c.command(), Command::kNone);
  CommandLine d;
  p = Parse(d, {"help", "models", "save"});
  EXPECT_EQ(p.done, 0);
  EXPECT_EQ(p.out.find("usage: tcpcal models save [flags] NAME FILE\n"), 0u)
      << p.out;
}

}  // namespace
}  // namespace tcpcal::cli
