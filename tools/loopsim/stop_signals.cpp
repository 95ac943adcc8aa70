#include "stop_signals.hpp"

#include <signal.h>

namespace loopsim::cli {

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signo) {
  g_stop_signal = signo;
  std::signal(signo, SIG_DFL);
}
}  // namespace

volatile std::sig_atomic_t& stop_signal_flag() { return g_stop_signal; }

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // writes in progress complete instead of failing with EINTR
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace loopsim::cli
