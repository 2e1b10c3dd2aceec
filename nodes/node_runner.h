#pragma once
/// The part of every node's main() after its flags: one runner, shared by all nodes (the Fast DDS
/// examples' shape, a tiny main over an application class with Run()).
///
///   return RunNode(name, [&] { return std::make_unique<IkNode>(model, config); });
///
/// RunNode installs the SIGINT/SIGTERM handler, builds the node with `make` (which loads files and
/// creates the participant), prints the node's Banner() as its first line, runs it until a stop
/// signal or its --duration, and prints its Summary(). A Node offers
///   std::string Banner() const;   // what runs: files, rates, options (after "<name>: ")
///   void Run();                   // until StopRequested() or the configured --duration
///   std::string Summary() const;  // the totals, one or more lines
/// Any exception (an unreadable model, a participant that cannot be created) is printed as
/// "<name>: <what>" on stderr with exit status 1; flag errors exit 2 earlier (ParseNodeFlags).

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "nodes/stop_signal.h"

namespace mimic::nodes {

/// Calls config.Validate(); on std::invalid_argument prints "<name>: <what>" (the message names the
/// flag) and returns false, for main() to exit with status 2 as for any bad flag.
template <class Config>
bool ValidateNodeConfig(const Config& config, const std::string& name) {
  try {
    config.Validate();
    return true;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return false;
  }
}

template <class Make>
int RunNode(const std::string& name, Make make) {
  InstallStopHandler();
  try {
    auto node = make();
    std::printf("%s: %s\n", name.c_str(), node->Banner().c_str());
    std::fflush(stdout);
    node->Run();
    std::printf("%s\n", node->Summary().c_str());
    std::fflush(stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    return 1;
  }
}

}  // namespace mimic::nodes
