// Flag parsing and validation: values, defaults, and error messages that name the flag.
#include "nodes/flags.h"

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

struct Parsed {
  int domain = 0;
  double timeout = 0.1;
  std::string transport = "shm";
  bool verbose = false;
};

Flags MakeFlags(Parsed& p) {
  Flags f("mimic-test", "A test node.");
  f.Int("domain", &p.domain, "DDS domain", 0, 232);
  f.Double("timeout", &p.timeout, "silence before holding, s", 0.001, 10.0);
  f.String("transport", &p.transport, "transport", {"shm", "udp"});
  f.Bool("verbose", &p.verbose, "more output");
  return f;
}

Flags::Result Parse(Flags& f, std::vector<const char*> args) {
  args.insert(args.begin(), "mimic-test");
  return f.Parse(static_cast<int>(args.size()), args.data());
}

std::string ErrorOf(std::vector<const char*> args) {
  Parsed p;
  Flags f = MakeFlags(p);
  try {
    Parse(f, std::move(args));
  } catch (const FlagError& e) {
    return e.what();
  }
  return "";
}

TEST(Flags, ParsesBothFormsAndKeepsDefaults) {
  Parsed p;
  Flags f = MakeFlags(p);
  EXPECT_EQ(Parse(f, {"--domain", "7", "--transport=udp", "--verbose"}), Flags::kRun);
  EXPECT_EQ(p.domain, 7);
  EXPECT_EQ(p.transport, "udp");
  EXPECT_TRUE(p.verbose);
  EXPECT_DOUBLE_EQ(p.timeout, 0.1);  // untouched default
  EXPECT_EQ(Parse(f, {"--verbose=off", "--timeout", "0.25"}), Flags::kRun);
  EXPECT_FALSE(p.verbose);
  EXPECT_DOUBLE_EQ(p.timeout, 0.25);
}

TEST(Flags, ErrorsNameTheFlag) {
  EXPECT_EQ(ErrorOf({"--domain", "300"}), "--domain: expected an integer in [0, 232], got '300'");
  EXPECT_EQ(ErrorOf({"--domain", "3x"}), "--domain: expected an integer in [0, 232], got '3x'");
  EXPECT_EQ(ErrorOf({"--timeout=nan"}), "--timeout: expected a number in [0.001, 10], got 'nan'");
  EXPECT_EQ(ErrorOf({"--transport", "tcp"}), "--transport: expected one of shm, udp, got 'tcp'");
  EXPECT_EQ(ErrorOf({"--verbose=maybe"}), "--verbose: expected true or false, got 'maybe'");
  EXPECT_EQ(ErrorOf({"--rate", "5"}), "--rate: unknown flag (see --help)");
  EXPECT_EQ(ErrorOf({"--domain"}), "--domain: missing value");
  EXPECT_EQ(ErrorOf({"trial.c3d"}), "unexpected argument 'trial.c3d' (flags start with --; see --help)");
}

TEST(Flags, HelpListsEveryFlagWithItsDefault) {
  Parsed p;
  Flags f = MakeFlags(p);
  const std::string help = f.Help();
  EXPECT_NE(help.find("usage: mimic-test [flags]"), std::string::npos);
  EXPECT_NE(help.find("--domain VALUE"), std::string::npos);
  EXPECT_NE(help.find("(default: 0)"), std::string::npos);
  EXPECT_NE(help.find("(shm|udp)"), std::string::npos);
  EXPECT_NE(help.find("--verbose\n"), std::string::npos);
  testing::internal::CaptureStdout();
  EXPECT_EQ(Parse(f, {"--help"}), Flags::kHelp);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), help);
}

}  // namespace
}  // namespace mimic::nodes
