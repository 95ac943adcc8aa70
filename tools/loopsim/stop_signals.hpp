// SIGINT and SIGTERM for the long subcommands (run, render, sweep): the first one asks the work
// loop to stop at its next step, frame or job (it checks stop_signal()); the handler then restores
// the default action, so a second one ends the process at once. Exit code 128 + the signal.
#pragma once

#include <csignal>

namespace loopsim::cli {

// 0 until a stop was asked for, then SIGINT or SIGTERM. Written only by the handler.
volatile std::sig_atomic_t& stop_signal_flag();
inline int stop_signal() { return stop_signal_flag(); }
inline const char* stop_signal_name(int signo) { return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : "a signal"; }

void install_stop_handlers();

}  // namespace loopsim::cli
