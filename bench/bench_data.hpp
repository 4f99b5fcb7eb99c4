#pragma once
// The --data folder of the benchmark programs: external data sets, which the repository does not
// ship (README.md, "Test and benchmark data"). Each program's --help says which sets it reads.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

// Whether `data` was given and holds each of `needed` (folders relative to it). Otherwise prints
// "program: ..." to stderr, saying what is missing and what to pass, and returns false.
inline bool check_data_folder(const char* program, const std::filesystem::path& data,
                              const std::vector<std::string>& needed) {
  std::string sets;
  for (const std::string& name : needed) sets += (sets.empty() ? "" : ", ") + name + "/";
  if (data.empty()) {
    std::fprintf(stderr, "%s: --data DIR is required: a folder holding %s (--help describes the layout)\n",
                 program, sets.c_str());
    return false;
  }
  for (const std::string& name : needed)
    if (!std::filesystem::is_directory(data / name)) {
      std::fprintf(stderr, "%s: %s is not a folder: --data DIR must hold %s (--help describes the layout)\n",
                   program, (data / name).string().c_str(), sets.c_str());
      return false;
    }
  return true;
}

// Prints a program's --help text; returns the exit status 0.
inline int print_usage(const char* text) {
  std::fputs(text, stdout);
  return 0;
}
