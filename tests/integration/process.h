#pragma once
// A child process for the integration tests: started with extra environment variables, its stdout and
// stderr in a log file, killed with the test (PR_SET_PDEATHSIG), stopped with SIGTERM then SIGKILL.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "nodes/clock.h"

namespace mimic::nodes {

class Process {
 public:
  /// Starts `argv` with `env` added to this environment; stdout and stderr go to `log`.
  Process(std::vector<std::string> argv, const std::vector<std::string>& env, std::string log) : log_(std::move(log)) {
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlives the test
      if (getppid() != parent) _exit(127);
      for (const auto& e : env) putenv(strdup(e.c_str()));
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Process() { Stop(); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  /// SIGTERM, then SIGKILL after 5 s; returns the exit status (-1 if killed or never started).
  int Stop() {
    if (pid_ <= 0) return status_;
    if (!Exited()) kill(pid_, SIGTERM);
    for (int i = 0; i < 100 && !Exited(); ++i) SleepUntilNs(MonotonicNs() + 50'000'000);
    if (!Exited()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      status_ = -1;
    }
    pid_ = -1;
    return status_;
  }
  bool Exited() {
    int raw = 0;
    if (pid_ <= 0) return true;
    if (waitpid(pid_, &raw, WNOHANG) != pid_) return false;
    status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    pid_ = -1;
    return true;
  }
  std::string Output() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::vector<std::string> Lines() const {
    std::vector<std::string> lines;
    std::stringstream ss(Output());
    for (std::string l; std::getline(ss, l);) lines.push_back(l);
    return lines;
  }
  int status() const { return status_; }

 private:
  std::string log_;
  pid_t pid_ = -1;
  int status_ = -1;
};

}  // namespace mimic::nodes
