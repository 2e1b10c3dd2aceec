#pragma once
/// Clean stop on SIGINT / SIGTERM: the handler only sets a flag that every loop polls (loops wait
/// with timeouts of at most 100 ms). A second signal while stopping exits at once (status 128+sig).

namespace mimic::nodes {

/// Installs the SIGINT and SIGTERM handlers (sigaction, no SA_RESTART). Call once from main().
void InstallStopHandler();

/// Whether a stop was requested (by a signal or RequestStop()).
bool StopRequested();

/// Requests a stop, as a signal would (for --duration and for tests).
void RequestStop();

/// Clears a request (tests only: a process stops once).
void ClearStopRequest();

/// The signal that requested the stop, or 0.
int StopSignalNumber();

}  // namespace mimic::nodes
