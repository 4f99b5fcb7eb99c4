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

namespace {

// The data sets the tests use (for the messages of the tests that skip without them).
constexpr const char* kDataSets = "synth-room/, synth-facade/, 7scenes-tsdf-fusion/, colmap-statuette/";

const char* environment(const char* name) {
  const char* value = std::getenv(name);
  return value && *value ? value : nullptr;
}

// Where test_data_dir() came from, for the messages.
std::string data_dir_origin() {
  if (const char* value = environment("INTRINSIC_TEST_DATA")) return std::string("INTRINSIC_TEST_DATA=") + value;
  if (const char* value = environment("INTRINSIC_SHARED_DATA")) return std::string("INTRINSIC_SHARED_DATA=") + value;
  return std::string("the configured -DINTRINSIC_TEST_DATA=") + INTRINSIC_TEST_DATA_DIR;
}

}  // namespace

std::optional<std::filesystem::path> test_data_dir() {
  // INTRINSIC_SHARED_DATA: the variable's former name, still read.
  for (const char* name : {"INTRINSIC_TEST_DATA", "INTRINSIC_SHARED_DATA"})
    if (const char* value = environment(name)) return std::filesystem::path(value);
  const std::string configured = INTRINSIC_TEST_DATA_DIR;
  if (!configured.empty()) return std::filesystem::path(configured);
  return std::nullopt;
}

TestData::TestData(const std::string& name) {
  const std::string how = "set INTRINSIC_TEST_DATA=/path/to/data (a data folder laid out as " + std::string(kDataSets) +
                          ", each set as its README describes) or configure with -DINTRINSIC_TEST_DATA=/path/to/data";
  const auto root = test_data_dir();
  if (!root) {
    missing_ = "needs the external data set " + name + "/, and no test data folder is given: " + how;
    return;
  }
  const std::filesystem::path dir = *root / name;
  std::error_code error;
  if (std::filesystem::is_directory(dir, error)) {
    path_ = dir;
    return;
  }
  missing_ = "needs the external data set " + name + "/, which is not in the test data folder (" + dir.string() +
             " is not a folder; from " + data_dir_origin() + "): " + how;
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
