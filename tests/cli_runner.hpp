#pragma once
// Runs the hybridsim executable for end-to-end tests and captures its output.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

struct CliResult {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The lines of a command's output.
inline std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string l;
  while (std::getline(ss, l)) out.push_back(l);
  return out;
}

/// Runs `hybridsim ARGS` (ARGS is shell text) and returns its exit code, stdout and stderr.
inline CliResult run_cli(const std::string& args) {
  char dir_tmpl[] = "/tmp/hybridsim-cli-XXXXXX";
  const std::string dir = mkdtemp(dir_tmpl);
  // LCM's default transport is UDP multicast on the host network, which tests must never
  // use: every CLI run in the tests defaults to the in-process memq:// provider instead
  // (tests that need udpm make their own network namespace).
  const std::string cmd = "LCM_DEFAULT_URL=memq:// " + std::string(HYBRIDSIM_CLI) + " " + args + " >" + dir +
                          "/out 2>" + dir + "/err";
  CliResult r;
  const int st = std::system(cmd.c_str());
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(dir + "/out");
  r.err = slurp(dir + "/err");
  std::remove((dir + "/out").c_str());
  std::remove((dir + "/err").c_str());
  rmdir(dir.c_str());
  return r;
}
