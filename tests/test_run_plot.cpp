// run --plot FILE: the figure is made (through tools/plot-run) and says what the run and
// the theory say; a bad path or a missing matplotlib fails before the run; a failed plot
// leaves no file behind.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "cli_runner.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kRun = "run --clock virtual --no-lcm --aT 0.1 --update --duration 4s";

struct TempDir {
  TempDir() {
    char tmpl[] = "/tmp/hybridsim-plot-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string path;
};

CliResult run_env(const std::string& env, const std::string& args) {
  TempDir d;
  const std::string cmd = "LCM_DEFAULT_URL=memq:// " + env + " " + std::string(HYBRIDSIM_CLI) + " " + args +
                          " >" + d.path + "/out 2>" + d.path + "/err";
  CliResult r;
  const int st = std::system(cmd.c_str());
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(d.path + "/out");
  r.err = slurp(d.path + "/err");
  return r;
}

TEST(RunPlot, DrawsTheRunWithTheTheorysFiguresAndLeavesNoTemporaryFile) {
  TempDir d;
  const std::string svg = d.path + "/run.svg", json = d.path + "/run.json";
  const CliResult r = run_cli(kRun + " --json " + json + " --plot " + svg + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string fig = slurp(svg);
  ASSERT_NE(fig.find("<svg"), std::string::npos);
  // The figure's figures are the run's own (its summary JSON), to the 6 digits it prints.
  const auto j = nlohmann::json::parse(slurp(json));
  char want[64];
  std::snprintf(want, sizeof want, "theory %.6f", j["theory"]["exact"]["zeta_hat"].get<double>());
  EXPECT_NE(fig.find(want), std::string::npos) << want;
  std::snprintf(want, sizeof want, "measured %.6f", j["measured"]["freq_ratio"].get<double>());
  EXPECT_NE(fig.find(want), std::string::npos) << want;
  for (const char* label : {"continuous loop", "hybrid loop", "theory envelope", "continuous)"})
    EXPECT_NE(fig.find(label), std::string::npos) << label;
  // Mathtext symbols, not ASCII stand-ins.
  for (const char* ascii : {"omega^/", "omega^ /", "zeta^ -", "sigma^/", "sigma^ /"})
    EXPECT_EQ(fig.find(ascii), std::string::npos) << ascii;
  EXPECT_NE(fig.find("\\hat\\zeta"), std::string::npos);
  int files = 0;
  for (const auto& e : fs::directory_iterator(d.path))
    files += e.path().filename().string()[0] == '.' ? 100 : 1;
  EXPECT_EQ(files, 2) << "only run.svg and run.json";
}

TEST(RunPlot, PngAndPdfByTheName) {
  TempDir d;
  for (const std::string ext : {"png", "pdf"}) {
    const std::string out = d.path + "/run." + ext;
    const CliResult r = run_cli("run --clock virtual --no-lcm --aT 0.05 --duration 2s -q --plot " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string bytes = slurp(out);
    EXPECT_EQ(bytes.substr(0, 4), ext == "png" ? std::string("\x89PNG") : std::string("%PDF")) << ext;
  }
}

TEST(RunPlot, AnUnwritableOrUnknownPathFailsBeforeTheRun) {
  TempDir d;
  const std::string csv = d.path + "/frames.csv";
  for (const std::string& bad :
       {std::string("/nonexistent-dir/run.svg"), d.path + "/run.txt", std::string("-"), d.path}) {
    const CliResult r = run_cli(kRun + " --csv " + csv + " --plot " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_EQ(r.err.rfind("hybridsim: error: --plot: ", 0), 0u) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_FALSE(fs::exists(csv)) << "no frame before the check";
  }
}

TEST(RunPlot, AMissingMatplotlibIsAClearErrorBeforeTheRun) {
  TempDir d;
  const std::string csv = d.path + "/frames.csv", svg = d.path + "/run.svg";
  const CliResult r = run_env("HYBRIDSIM_PYTHON=/bin/false", kRun + " --csv " + csv + " --plot " + svg);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(
      r.err.find("--plot: needs python3 with matplotlib: install the Debian package python3-matplotlib"),
      std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(csv));
  EXPECT_FALSE(fs::exists(svg));
}

TEST(RunPlot, AFailedPlotLeavesNoFigure) {
  TempDir d;
  const std::string svg = d.path + "/run.svg";
  const CliResult r = run_env("HYBRIDSIM_PLOT_RUN=/bin/false", kRun + " -q --plot " + svg);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("--plot: /bin/false failed (exit 1)"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(d.path)) << "neither the figure nor its temporary name";
}

}  // namespace
