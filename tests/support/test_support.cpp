#include "support/test_support.hpp"

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

namespace intrinsic::test {

TempDir::TempDir() {
  std::random_device device;
  const auto base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    auto candidate = base / ("intrinsic-test-" + std::to_string(device()));
    if (std::filesystem::create_directory(candidate)) {
      path_ = candidate;
      return;
    }
  }
  throw std::runtime_error("TempDir: could not create a directory");
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::optional<std::filesystem::path> shared_data(const std::string& name) {
  // The environment variable INTRINSIC_SHARED_DATA overrides the configured folder.
  const char* configured = std::getenv("INTRINSIC_SHARED_DATA");
  const std::filesystem::path root = configured ? configured : INTRINSIC_SHARED_DATA_DIR;
  const std::filesystem::path dir = root / name;
  if (std::filesystem::is_directory(dir)) return dir;
  return std::nullopt;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("write_text: cannot write " + path.string());
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

ToolRun run_tool(const std::string& tool, const std::string& arguments, const TempDir& dir) {
  const std::string command =
      tool + " " + arguments + " > " + (dir / "stdout").string() + " 2> " + (dir / "stderr").string();
  ToolRun run;
  run.status = std::system(command.c_str());
  run.out = read_text(dir / "stdout");
  run.err = read_text(dir / "stderr");
  return run;
}

double max_abs_difference(const ImageF& a, const ImageF& b) {
  EXPECT_TRUE(a.same_shape(b));
  if (!a.same_shape(b)) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(a.data()[i] - b.data()[i])));
  return worst;
}

}  // namespace intrinsic::test
