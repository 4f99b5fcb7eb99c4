#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace intrinsic::tools {

// Parses the command line into `app` and runs `body`. Parse errors print CLI11's message and
// usage; an exception from `body` prints "error: <message>" to stderr. Returns the process's
// exit code: body's result, or non-zero on any error.
int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

// Adds --threads N (0 = all cores, the default) and applies it before the body runs.
void add_threads_option(CLI::App& app);

}  // namespace intrinsic::tools
