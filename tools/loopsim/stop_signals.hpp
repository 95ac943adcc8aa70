// SIGINT and SIGTERM for the long subcommands (run, render, sweep): the first one asks the work
// loop to stop at its next step, frame or job (it checks stop_signal()); the handler then restores
// the default action, so a second one ends the process at once. Exit code 128 + the signal.
#pragma once

#include <csignal>

#include "app/run_scene.hpp"  // stop_signal_name

namespace loopsim::cli {

// 0 until a stop was asked for, then SIGINT or SIGTERM. Written only by the handler.
volatile std::sig_atomic_t& stop_signal_flag();
inline int stop_signal() { return stop_signal_flag(); }

void install_stop_handlers();

}  // namespace loopsim::cli
