// SPDX-License-Identifier: MIT
// Runs the vkskin executable as a user would and captures what it prints.
#pragma once

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vkskin::cli_test {

struct CliRun {
  int status = -1;
  std::string out, err;
};

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Under the build tree, so that test runs of two build trees never share files.
inline std::filesystem::path scratch_root() { return std::filesystem::path(VKSKIN_TEST_SCRATCH); }

// A fresh, empty scratch folder for the current test.
// A path as one shell word.
inline std::string quote(const std::filesystem::path& p) {
  std::string q = "'";  // not "'" + string: g++ 12 warns falsely (-Wrestrict) on that form
  q += p.string();
  return q + "'";
}

inline std::filesystem::path scratch_dir() {
  const testing::TestInfo* info = testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const std::filesystem::path dir = scratch_root() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// `args` is appended to the executable's path as shell words (the tests quote what needs it).
inline CliRun run_vkskin(const std::string& args, const std::string& env = "") {
  const std::filesystem::path dir = scratch_root() / "_runs";
  std::filesystem::create_directories(dir);
  static int counter = 0;
  const std::string stem = (dir / (std::to_string(::getpid()) + "_" + std::to_string(counter++))).string();
  const std::string command =
      env + " '" VKSKIN_EXE "' " + args + " > '" + stem + ".out' 2> '" + stem + ".err' < /dev/null";
  const int raw = std::system(command.c_str());
  CliRun run;
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  run.out = read_text(stem + ".out");
  run.err = read_text(stem + ".err");
  std::filesystem::remove(stem + ".out");
  std::filesystem::remove(stem + ".err");
  return run;
}

inline std::string model(const std::string& name) { return std::string("'") + VKSKIN_MODELS_DIR + "/" + name + "'"; }

// The lines of stderr that are not warnings.
inline std::vector<std::string> error_lines(const std::string& err) {
  std::vector<std::string> lines;
  std::istringstream s(err);
  for (std::string line; std::getline(s, line);) {
    if (line.rfind("warning: ", 0) != 0) lines.push_back(line);
  }
  return lines;
}

// SPEC section 8: exit status in 1..127 and exactly one "error: " line naming what it should.
inline void expect_one_error(const CliRun& run, const std::string& must_contain) {
  EXPECT_GE(run.status, 1);
  EXPECT_LT(run.status, 128);
  const std::vector<std::string> lines = error_lines(run.err);
  ASSERT_EQ(lines.size(), 1u) << run.err;
  EXPECT_EQ(lines[0].rfind("error: ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find(must_contain), std::string::npos) << lines[0];
}

}  // namespace vkskin::cli_test
