// The command-line conventions that tcpcal and tcpcal-bench share on CLI11
// (cli/cli11_flags.h).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli11_flags.h"

namespace tcpcal::flags {
namespace {

using Args = std::vector<std::string>;

enum class Loss { kNone, kCauchy, kSoftL1 };

// A two-level program with one flag of every kind, as tcpcal declares them.
struct Program {
  std::string out = "bench-out";
  std::string note;
  bool plot = true;
  bool quiet = false;
  int n = 1;
  int threads = 0;
  double sigma_mm = 0.0;
  double timeout_s = 30.0;
  std::vector<double> point;
  Loss loss = Loss::kCauchy;
  std::vector<std::string> files;
  std::string server = "127.0.0.1:50051";
  std::string robot, tool;
  std::string even;

  std::unique_ptr<CLI::App> app = NewApp("prog", "A test program.", "prog 1.0");
  CLI::App* solve = app->add_subcommand(
      "solve", "solve the logs in FILE...\n\nReads them, then solves them.");
  CLI::App* tools = app->add_subcommand("tools", "the tool library");
  CLI::App* show = AddSubcommandWithParentFlags(tools, "show", "one tool");
  CLI::App* list = AddSubcommandWithParentFlags(tools, "list", "every tool");

  std::ostringstream stdout_, stderr_;

  Program() {
    solve->footer("exit status: 0 when every problem is OK.");
    AddText(solve, "--out", &out, "output folder");
    AddText(solve, "--note", &note, "a note");
    AddBool(solve, "--plot", "--no-plot,--noplot", &plot, "write plots");
    AddSwitch(solve, "--quiet", &quiet, "no progress");
    AddInt(solve, "--n", &n, 1, 10, "a count");
    AddInt(solve, "--threads", &threads, 0, std::numeric_limits<int>::max(),
           "threads");
    AddNumber(solve, "--sigma", &sigma_mm, Range::AtLeast(0),
              "touch noise per axis, mm")
        ->type_name("MM")
        ->default_str("estimated")
        ->group("estimation");
    AddNumber(solve, "--timeout,--time_out", &timeout_s, Range::Above(0),
              "give up after this long")
        ->type_name("S");
    AddNumberList(solve, "--reference-tcp,--reference_tcp", &point,
                  {Range(), 3, 4, "X,Y,Z or X,Y,Z,SIGMA"},
                  "the reference TCP, mm")
        ->type_name("X,Y,Z[,SIGMA]")
        ->group("method");
    AddChoice(solve, "--loss", &loss,
              {{"none", Loss::kNone},
               {"cauchy", Loss::kCauchy},
               {"soft_l1", Loss::kSoftL1, {"soft-l1"}}},
              "robust loss")
        ->group("estimation");
    solve->add_option("FILE", files, "approach logs (CSV)")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    AddValue(
        solve, "--even",
        [this](const std::string& text, std::string* why) {
          if (text.size() % 2 != 0) {
            *why = "'" + text + "' has an odd length";
            return false;
          }
          even = text;
          return true;
        },
        "text of even length", "TEXT", "");
    AddText(tools, "--server", &server, "tcpcal-server")
        ->type_name("HOST:PORT")
        ->group("server");
    show->add_option("ROBOT", robot)->required();
    show->add_option("TOOL", tool)->required();
  }

  // The exit status when the run ends in Parse, -1 when it goes on.
  int Run(const Args& args) {
    stdout_.str("");
    stderr_.str("");
    const std::optional<int> done = Parse(*app, args, stdout_, stderr_);
    return done.value_or(-1);
  }
  std::string out_text() const { return stdout_.str(); }
  std::string err_text() const { return stderr_.str(); }
};

TEST(Cli11Flags, StoresEveryKindOfFlagAnywhereOnTheLine) {
  Program p;
  ASSERT_EQ(p.Run({"solve", "a.csv", "--out=x", "--note", "--looks-like-a-flag",
                   "--no-plot", "--quiet", "--n", "3", "--sigma=0.1",
                   "--timeout", "2.5", "--reference-tcp", "-1,2,3.5", "--loss",
                   "soft-l1", "b.csv"}),
            -1)
      << p.err_text();
  EXPECT_TRUE(p.app->got_subcommand(p.solve));
  EXPECT_EQ(p.files, (Args{"a.csv", "b.csv"}));
  EXPECT_EQ(p.out, "x");
  EXPECT_EQ(p.note, "--looks-like-a-flag");
  EXPECT_FALSE(p.plot);
  EXPECT_TRUE(p.quiet);
  EXPECT_EQ(p.n, 3);
  EXPECT_EQ(p.sigma_mm, 0.1);
  EXPECT_EQ(p.timeout_s, 2.5);
  EXPECT_EQ(p.point, (std::vector<double>{-1, 2, 3.5}));
  EXPECT_EQ(p.loss, Loss::kSoftL1);
  EXPECT_EQ(p.err_text(), "");
}

TEST(Cli11Flags, TheLastOfARepeatedFlagCountsAndDoubleDashEndsFlags) {
  Program p;
  ASSERT_EQ(p.Run({"solve", "--n", "2", "--n", "4", "--", "--n", "-x.csv"}), -1)
      << p.err_text();
  EXPECT_EQ(p.n, 4);
  EXPECT_EQ(p.files, (Args{"--n", "-x.csv"}));
}

TEST(Cli11Flags, OldSpellingsAreHiddenAliases) {
  Program p;
  ASSERT_EQ(
      p.Run({"solve", "--reference_tcp", "1,2,3", "--time_out=4", "--noplot"}),
      -1)
      << p.err_text();
  EXPECT_EQ(p.point, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(p.timeout_s, 4.0);
  EXPECT_FALSE(p.plot);
  ASSERT_EQ(p.Run({"solve", "--help"}), 0);
  EXPECT_EQ(p.out_text().find("reference_tcp"), std::string::npos);
  EXPECT_EQ(p.out_text().find("time_out"), std::string::npos);
  EXPECT_EQ(p.out_text().find("--noplot"), std::string::npos);
}

TEST(Cli11Flags, NumbersAreParsedAsStrtodDoes) {
  // Just above the midpoint of 1 and the next double: strtod rounds up;
  // through long double (CLI11's own converter) it would round to even, 1.
  Program p;
  ASSERT_EQ(p.Run({"solve", "--sigma",
                   "1.000000000000000111022303289696266595390841680490723319962"
                   "85356581211090087890625"}),
            -1)
      << p.err_text();
  EXPECT_EQ(p.sigma_mm, std::nextafter(1.0, 2.0));
}

// "prog solve: WHAT" and the pointer to the help, exit status 2.
void ExpectUsageError(Program& p, const Args& args, const std::string& where,
                      const std::string& what) {
  EXPECT_EQ(p.Run(args), kExitUsage) << args.back();
  EXPECT_EQ(p.err_text(),
            where + ": " + what + "\nRun `" + where + " --help` for usage.\n");
  EXPECT_EQ(p.out_text(), "");
}

TEST(Cli11Flags, AMisspeltFlagGetsDidYouMean) {
  Program p;
  ExpectUsageError(p, {"solve", "--lsos", "none", "a.csv"}, "prog solve",
                   "unknown option --lsos; did you mean --loss?");
  ExpectUsageError(p, {"solve", "--sigm=1"}, "prog solve",
                   "unknown option --sigm; did you mean --sigma?");
  ExpectUsageError(p, {"solve", "--reference-tpc", "1,2,3"}, "prog solve",
                   "unknown option --reference-tpc; did you mean "
                   "--reference-tcp?");
  ExpectUsageError(p, {"solve", "--frobnicate"}, "prog solve",
                   "unknown option --frobnicate");
  // A flag of the parent, given after the subcommand.
  ExpectUsageError(p, {"tools", "show", "r", "t", "--sever", "h:1"},
                   "prog tools show",
                   "unknown option --sever; did you mean --server?");
  // Before a missing operand, the typo is the likelier cause.
  ExpectUsageError(p, {"tools", "show", "--sever", "h:1", "r"},
                   "prog tools show",
                   "unknown option --sever; did you mean --server?");
}

TEST(Cli11Flags, AMisspeltCommandGetsDidYouMean) {
  Program p;
  ExpectUsageError(p, {"slove", "a.csv"}, "prog",
                   "unknown command 'slove'; did you mean 'solve'?");
  ExpectUsageError(p, {"frobnicate"}, "prog", "unknown command 'frobnicate'");
  ExpectUsageError(p, {"tools", "shwo", "r", "t"}, "prog tools",
                   "unknown subcommand 'shwo'; did you mean 'show'?");
  ExpectUsageError(p, {"tools"}, "prog tools",
                   "no subcommand given: one of show, list");
}

TEST(Cli11Flags, RefusedValuesSayWhy) {
  Program p;
  ExpectUsageError(p, {"solve", "--loss", "wobbly"}, "prog solve",
                   "--loss: 'wobbly' is not one of none, cauchy, soft_l1");
  ExpectUsageError(p, {"solve", "--sigma", "-1"}, "prog solve",
                   "--sigma: '-1' is not a number >= 0");
  ExpectUsageError(p, {"solve", "--sigma", "nan"}, "prog solve",
                   "--sigma: 'nan' is not a number >= 0");
  ExpectUsageError(p, {"solve", "--timeout", "0"}, "prog solve",
                   "--timeout: '0' is not a number > 0");
  ExpectUsageError(p, {"solve", "--n", "11"}, "prog solve",
                   "--n: '11' is not an integer in [1, 10]");
  ExpectUsageError(p, {"solve", "--n", "2x"}, "prog solve",
                   "--n: '2x' is not an integer in [1, 10]");
  ExpectUsageError(p, {"solve", "--reference-tcp", "1,2"}, "prog solve",
                   "--reference-tcp: expected X,Y,Z or X,Y,Z,SIGMA, got '1,2'");
  ExpectUsageError(p, {"solve", "--reference_tcp", "1,x,3"}, "prog solve",
                   "--reference-tcp: 'x' is not a finite number");
  ExpectUsageError(p, {"solve", "a.csv", "--loss"}, "prog solve",
                   "--loss needs a value");
  ExpectUsageError(p, {"solve", "--plot=maybe"}, "prog solve",
                   "--plot: 'maybe' is not true or false");
  ExpectUsageError(p, {"solve", "--threads", "-1"}, "prog solve",
                   "--threads: '-1' is not an integer >= 0");
  ExpectUsageError(p, {"solve", "--even", "abc"}, "prog solve",
                   "--even: 'abc' has an odd length");
  EXPECT_EQ(p.Run({"solve", "--even", "ab"}), -1);
  EXPECT_EQ(p.even, "ab");
}

TEST(Cli11Flags, OperandsAreCounted) {
  Program p;
  ExpectUsageError(p, {"tools", "show", "r"}, "prog tools show",
                   "missing TOOL (usage: prog tools show [flags] ROBOT TOOL)");
  ExpectUsageError(p, {"tools", "show", "r", "t", "u"}, "prog tools show",
                   "unexpected argument 'u'");
  ASSERT_EQ(p.Run({"tools", "show", "r", "t", "--server", "h:7"}), -1)
      << p.err_text();
  EXPECT_EQ(p.robot, "r");
  EXPECT_EQ(p.tool, "t");
  EXPECT_EQ(p.server, "h:7");
  EXPECT_TRUE(p.tools->got_subcommand(p.show));
}

TEST(Cli11Flags, HelpIsMadeFromTheDefinitions) {
  Program p;
  ASSERT_EQ(p.Run({"solve", "-h"}), 0);
  const std::string help = p.out_text();
  EXPECT_EQ(help.find("usage: prog solve [flags] [FILE...]\n\n"
                      "solve the logs in FILE...\n\n"
                      "Reads them, then solves them.\n\narguments:\n"
                      "  FILE                 approach logs (CSV)\n"),
            0u)
      << help;
  for (const char* entry :
       {"\nmethod:\n  --reference-tcp X,Y,Z[,SIGMA]\n"
        "                       the reference TCP, mm (comma-separated)\n",
        "\nestimation:\n"
        "  --sigma MM           touch noise per axis, mm (>= 0; default: "
        "estimated)\n"
        "  --loss NAME          robust loss (one of none, cauchy, soft_l1; "
        "default:\n                       cauchy)\n",
        "\nflags:\n",
        "  --out TEXT           output folder (default: bench-out)\n",
        "  --note TEXT          a note\n",
        "  --plot, --no-plot    write plots (default: true)\n",
        "  --quiet              no progress\n",
        "  --n N                a count [1, 10] (default: 1)\n",
        "  --threads N          threads (>= 0; default: 0)\n",
        "  --timeout S          give up after this long (> 0; default: 30)\n",
        "  -h, --help           this text\n"
        "\nexit status: 0 when every problem is OK.\n"}) {
    EXPECT_NE(help.find(entry), std::string::npos) << entry << "\nin\n" << help;
  }
  // The same from `help solve`; the top level lists the commands.
  EXPECT_EQ(p.Run({"help", "solve"}), 0);
  EXPECT_EQ(p.out_text(), help);
  EXPECT_EQ(p.Run({"--help"}), 0);
  EXPECT_NE(
      p.out_text().find("usage: prog COMMAND [flags] ...\n\n"
                        "A test program.\n\ncommands:\n"
                        "  solve [FILE...]    solve the logs in FILE...\n"
                        "  tools              the tool library\n"
                        "  help [COMMAND...]  this text, or the help of a "
                        "command and its subcommands\n"),
      std::string::npos)
      << p.out_text();
  ExpectUsageError(p, {"help", "slove"}, "prog help",
                   "no command 'slove'; did you mean 'solve'?");
}

TEST(Cli11Flags, ASubcommandsHelpListsItsParentsFlags) {
  Program p;
  ASSERT_EQ(p.Run({"help", "tools", "show"}), 0);
  EXPECT_EQ(
      p.out_text(),
      "usage: prog tools show [flags] ROBOT TOOL\n\none tool\n\n"
      "flags:\n"
      "  -h, --help           this text\n\n"
      "server:\n"
      "  --server HOST:PORT   tcpcal-server (default: 127.0.0.1:50051)\n");
  ASSERT_EQ(p.Run({"tools", "--help"}), 0);
  EXPECT_NE(p.out_text().find("subcommands:\n  show ROBOT TOOL  one tool\n"
                              "  list             every tool\n"),
            std::string::npos)
      << p.out_text();
}

TEST(Cli11Flags, TheProgramsOwnUsageErrorsLookTheSame) {
  Program p;
  ASSERT_EQ(p.Run({"solve"}), -1);
  std::ostringstream err;
  EXPECT_EQ(UsageError(*p.solve, "no FILE given", err), kExitUsage);
  EXPECT_EQ(err.str(),
            "prog solve: no FILE given\nRun `prog solve --help` for usage.\n");
}

TEST(Cli11Flags, TheBareProgramPrintsItsHelpAsAnError) {
  Program p;
  EXPECT_EQ(p.Run({}), kExitUsage);
  EXPECT_EQ(p.out_text(), "");
  EXPECT_EQ(p.err_text().find("usage: prog COMMAND"), 0u) << p.err_text();
  EXPECT_EQ(p.Run({"--version"}), 0);
  EXPECT_EQ(p.out_text(), "prog 1.0\n");
}

TEST(Suggest, EditsPrefixesAndTies) {
  const Args names = {"--loss",        "--loss-scale", "--format",
                      "--formulation", "--sigma",      "--pin"};
  EXPECT_EQ(Suggest("--lsos", names), "--loss");
  EXPECT_EQ(Suggest("--loss_scale", names), "--loss-scale");
  EXPECT_EQ(Suggest("--loss-sclae", names), "--loss-scale");
  EXPECT_EQ(Suggest("--form", names), "--format or --formulation");
  EXPECT_EQ(Suggest("--SIGMA", names), "--sigma");
  EXPECT_EQ(Suggest("--los", names), "--loss or --loss-scale");
  EXPECT_EQ(Suggest("--sgima", names), "--sigma");
  EXPECT_EQ(Suggest("--x", names), "");
  EXPECT_EQ(Suggest("--pni", names), "--pin");
  EXPECT_EQ(Suggest("--wobbly", names), "");
}

}  // namespace
}  // namespace tcpcal::flags
