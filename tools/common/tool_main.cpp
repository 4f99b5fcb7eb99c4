#include "common/tool_main.hpp"

#include <exception>
#include <iostream>

#include "intrinsic/core/parallel.hpp"

namespace intrinsic::tools {

int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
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
      ->check(CLI::NonNegativeNumber);
}

}  // namespace intrinsic::tools
