#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace intrinsic::tools {

// Parses the command line into `app` and runs `body`. Parse errors print "error: ", CLI11's
// message and usage; an exception from `body` prints "error: <message>" to stderr. Returns the
// process's exit code: body's result, or non-zero on any error. SIGINT, SIGTERM, SIGHUP and
// SIGQUIT first remove the files being written (io::remove_writes_in_progress) and the staging
// folders of output folders not yet committed (StagedFolder); SIGXFSZ is ignored, so that a write
// past `ulimit -f` fails as an error. Call it before anything starts a thread.
int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

// Number checks for options, like CLI11's PositiveNumber and NonNegativeNumber, whose messages
// spell out the largest double as the range's upper end; these say "must be > 0, got 0".
extern const CLI::Validator kPositiveNumber;
extern const CLI::Validator kNonNegativeNumber;

// Adds --threads N (0 = all cores, the default) and applies it before the body runs.
void add_threads_option(CLI::App& app);

}  // namespace intrinsic::tools
