#include "common/tool_main.hpp"

#include <exception>
#include <iostream>
#include <string>

#include <thread>

#include <pthread.h>
#include <csignal>

#include "intrinsic/core/parallel.hpp"
#include "common/output_folder.hpp"
#include "intrinsic/io/atomic_file.hpp"

namespace intrinsic::tools {
namespace {

// Ctrl-C, a kill or a closed terminal: the signals are blocked in every thread (the mask is set
// before any thread starts, and threads inherit it), and one thread waits for them. It removes
// the files being written and the staging folders of unfinished output folders, work a signal
// handler could not do safely, then lets the signal take its default course, so the exit status
// still tells which signal it was.
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

void clean_up_on_stop_signals() {
  sigset_t signals;
  sigemptyset(&signals);
  for (const int signal : kStopSignals) sigaddset(&signals, signal);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::thread([signals] {
    int signal = 0;
    if (sigwait(&signals, &signal) != 0) return;
    io::remove_writes_in_progress();
    remove_staging_folders();
    std::signal(signal, SIG_DFL);
    sigset_t this_one;
    sigemptyset(&this_one);
    sigaddset(&this_one, signal);
    pthread_sigmask(SIG_UNBLOCK, &this_one, nullptr);
    std::raise(signal);
  }).detach();
}

void install_signal_handlers() {
  clean_up_on_stop_signals();
  // Past a file size limit (ulimit -f) a write then fails with EFBIG, which the writers report as
  // an error naming the file, instead of the process being killed mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
}

// A number > 0, or >= 0 when zero is allowed.
CLI::Validator sign_check(bool zero_allowed) {
  const std::string rule = zero_allowed ? "must be >= 0" : "must be > 0";
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value)) return "must be a number, got " + text;
        return value > 0.0 || (zero_allowed && value == 0.0) ? "" : rule + ", got " + text;
      },
      zero_allowed ? "NONNEGATIVE" : "POSITIVE");
}

}  // namespace

const CLI::Validator kPositiveNumber = sign_check(false);
const CLI::Validator kNonNegativeNumber = sign_check(true);

int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  install_signal_handlers();
  // Option errors start with "error: " as the body's do, so that scripts and logs find every one.
  app.failure_message(
      [](const CLI::App* failed, const CLI::Error& e) { return "error: " + CLI::FailureMessage::simple(failed, e); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return body();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

void add_threads_option(CLI::App& app) {
  app.add_option_function<int>(
         "--threads", [](int threads) { set_thread_count(threads); },
         "Worker threads (0 = all cores)")
      ->default_val(0)
      ->check(kNonNegativeNumber);
}

}  // namespace intrinsic::tools
