// Every executable's --help against what it accepts and against the README's flags table: for each
// row of the table (README.md, "Flags of each executable"), the flags in the row are exactly the
// flags the executable accepts, and its --help (exit 0) names each of them. What it accepts: for a
// program on nodes/flags.h the flags it registers, which its generated --help lists; for a program
// that parses argv itself, the flags its source compares an argument with (`a == "--name"`).
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin";
const std::string kSource = MIMIC_SOURCE_DIR;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Runs `cmd`; its stdout and stderr, and its exit status.
std::pair<int, std::string> Shell(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return {-1, out};
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof(buf), p)) > 0;) out.append(buf, n);
  const int st = ::pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

/// The long flags (--name) in `text`.
std::set<std::string> FlagsIn(const std::string& text) {
  std::set<std::string> flags;
  static const std::regex flag(R"((^|[^A-Za-z0-9_-])(--[a-z][a-z0-9-]*))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), flag); it != std::sregex_iterator(); ++it) {
    flags.insert((*it)[2].str());
  }
  return flags;
}

std::string Join(const std::set<std::string>& s) {
  std::string out;
  for (const std::string& x : s) out += (out.empty() ? "" : " ") + x;
  return out.empty() ? "(none)" : out;
}

std::set<std::string> Minus(const std::set<std::string>& a, const std::set<std::string>& b) {
  std::set<std::string> d;
  for (const std::string& x : a) {
    if (!b.count(x)) d.insert(x);
  }
  return d;
}

/// The README's flags table: executable -> the flags in its row.
std::vector<std::pair<std::string, std::set<std::string>>> ReadmeFlags() {
  std::vector<std::pair<std::string, std::set<std::string>>> rows;
  std::istringstream in(ReadFile(kSource + "/README.md"));
  bool inside = false;
  static const std::regex row(R"(^\| `(mimic-[a-z0-9-]+)` \| (.*) \|$)");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("### Flags of each executable", 0) == 0) {
      inside = true;
      continue;
    }
    if (!inside) continue;
    if (line.rfind("#", 0) == 0) break;
    std::smatch m;
    if (std::regex_match(line, m, row)) rows.emplace_back(m[1].str(), FlagsIn(m[2].str()));
  }
  return rows;
}

/// The source of `exe`'s main(): tools/<name>.cc, nodes/<name>_main.cc or tools/<name>/main.cc.
fs::path MainSource(const std::string& exe) {
  std::string name = exe.substr(std::string("mimic-").size());
  std::string underscored = name;
  for (char& c : underscored) c = c == '-' ? '_' : c;
  for (const fs::path& p : {fs::path(kSource) / "tools" / (underscored + ".cc"), fs::path(kSource) / "nodes" / (underscored + "_main.cc"),
                            fs::path(kSource) / "tools" / underscored / "main.cc"}) {
    if (fs::exists(p)) return p;
  }
  return {};
}

TEST(HelpFlags, TheReadmeTableHasARowForEveryExecutable) {
  const auto rows = ReadmeFlags();
  ASSERT_FALSE(rows.empty()) << "README.md has no table under '### Flags of each executable'";
  std::set<std::string> listed;
  for (const auto& [exe, flags] : rows) listed.insert(exe);
  // every executable of the build: tools/*.cc, nodes/*_main.cc, tools/cyclone_subscriber
  std::set<std::string> programs;
  for (const auto& e : fs::directory_iterator(kSource + "/tools")) {
    const fs::path p = e.path();
    std::string stem = p.stem().string();
    for (char& c : stem) c = c == '_' ? '-' : c;
    if (p.extension() == ".cc") programs.insert("mimic-" + stem);
    if (e.is_directory() && fs::exists(p / "main.cc")) programs.insert("mimic-" + stem);
  }
  for (const auto& e : fs::directory_iterator(kSource + "/nodes")) {
    const std::string f = e.path().filename().string();
    if (f.size() > 8 && f.substr(f.size() - 8) == "_main.cc") programs.insert("mimic-" + f.substr(0, f.size() - 8));
  }
  EXPECT_EQ(Join(Minus(programs, listed)), "(none)") << "executables without a row in the README's flags table";
  EXPECT_EQ(Join(Minus(listed, programs)), "(none)") << "rows of the README's flags table without an executable";
}

TEST(HelpFlags, EachRowIsWhatTheExecutableAcceptsAndItsHelpNamesThem) {
  int checked = 0;
  std::vector<std::string> not_built;
  for (const auto& [exe, readme] : ReadmeFlags()) {
    SCOPED_TRACE(exe);
    const fs::path source = MainSource(exe);
    ASSERT_FALSE(source.empty()) << "no source for " << exe;
    if (!fs::exists(kBin + "/" + exe)) {
      not_built.push_back(exe);
      continue;
    }
    const auto [status, help] = Shell(kBin + "/" + exe + " --help");
    EXPECT_EQ(status, 0) << exe << " --help:\n" << help;
    const std::set<std::string> in_help = FlagsIn(help);
    const std::string code = ReadFile(source);
    std::set<std::string> accepted;
    if (code.find("Flags flags(") != std::string::npos || code.find("Flags flags{") != std::string::npos) {
      // nodes/flags.h generates the help from the registered flags: a line "  --name ..." each
      static const std::regex listed(R"((^|\n)  (--[a-z][a-z0-9-]*))");
      for (auto it = std::sregex_iterator(help.begin(), help.end(), listed); it != std::sregex_iterator(); ++it) {
        accepted.insert((*it)[2].str());
      }
    } else {
      static const std::regex compared(R"(\b(a|arg|flag)\s*==\s*"(--[a-z][a-z0-9-]*)\")");
      for (auto it = std::sregex_iterator(code.begin(), code.end(), compared); it != std::sregex_iterator(); ++it) {
        accepted.insert((*it)[2].str());
      }
      ASSERT_GT(accepted.size(), 1u) << source << ": no flag comparisons found (a == \"--name\")";
      EXPECT_EQ(Join(Minus(accepted, in_help)), "(none)") << exe << " accepts these flags, its --help does not name them";
    }
    EXPECT_TRUE(accepted.count("--help")) << exe << " does not take --help";
    EXPECT_EQ(Join(Minus(accepted, readme)), "(none)") << "flags of " << exe << " missing from its README row";
    EXPECT_EQ(Join(Minus(readme, accepted)), "(none)") << "flags in the README row of " << exe << " that it does not take";
    ++checked;
  }
  if (!not_built.empty()) {
    std::string list;
    for (const std::string& e : not_built) list += " " + e;
    std::printf("not built here, not checked:%s\n", list.c_str());
  }
  EXPECT_GT(checked, 10) << "too few executables built to check";
}

}  // namespace
