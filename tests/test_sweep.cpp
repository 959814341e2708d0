// `hybridsim sweep`: range parsing, the sweep's points against the theory and the
// closed forms, measured points against the exact theory, the CSV / JSON, and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/theory/closed_forms.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/analysis/sweep.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> out;
  std::string c;
  std::stringstream ss(line);
  while (std::getline(ss, c, ',')) out.push_back(c);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

void expect_input_error(const std::string& text, const std::string& want) {
  try {
    parse_sweep_values(text, "--zeta");
    ADD_FAILURE() << "'" << text << "' accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--zeta"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(SweepRange, LinearRangeIncludesBothEndsWithoutRoundOff) {
  const auto v = parse_sweep_values("0.05:0.95:0.05", "--zeta");
  ASSERT_EQ(v.size(), 19u);
  EXPECT_EQ(v.front(), 0.05);
  EXPECT_EQ(v[2], 0.15);  // not 0.15000000000000002
  EXPECT_EQ(v.back(), 0.95);
  EXPECT_EQ(parse_sweep_values("0:1:0.25", "--zeta"), (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  EXPECT_EQ(parse_sweep_values("0.3:0.3:0.1", "--zeta"), (std::vector<double>{0.3}));
}

TEST(SweepRange, GeometricRangeSingleValueAndList) {
  const auto g = parse_sweep_values("0.001:0.1:x10", "--aT");
  ASSERT_EQ(g.size(), 3u);
  EXPECT_NEAR(g[0], 0.001, 1e-15);
  EXPECT_NEAR(g[1], 0.01, 1e-15);
  EXPECT_NEAR(g[2], 0.1, 1e-15);
  EXPECT_EQ(parse_sweep_values("0.001:0.3:*1.25", "--aT").size(), 26u);
  EXPECT_EQ(parse_sweep_values("0.1", "--aT"), (std::vector<double>{0.1}));
  EXPECT_EQ(parse_sweep_values(" 0.1, 0.2 ,0.5", "--aT"), (std::vector<double>{0.1, 0.2, 0.5}));
}

TEST(SweepRange, BadRangesNameTheFlag) {
  expect_input_error("0.1:0.2", "bad range");
  expect_input_error("0.1:0.2:0.1:4", "bad range");
  expect_input_error("1:0:0.1", "start > end");
  expect_input_error("0:1:0", "step must be > 0");
  expect_input_error("0:1:-0.1", "step must be > 0");
  expect_input_error("0.01:1:x1", "factor must be > 1");
  expect_input_error("0:1:x2", "start > 0");
  expect_input_error("a:1:0.1", "not a");
  expect_input_error("0.1,,0.2", "empty item");
  expect_input_error("", "empty");
  expect_input_error("0:1:1e-9", "more than");
}

TEST(SweepValidate, RejectsNegativeZetaNonPositiveAtAndBadRatio) {
  SweepOptions o;
  o.zetas = {0.2, -0.1};
  EXPECT_THROW(validate(o), InputError);
  o.zetas = {0.2};
  o.aTs = {0.1, 0};
  EXPECT_THROW(validate(o), InputError);
  o.aTs = {0.1};
  o.tf_ratio = 0;
  EXPECT_THROW(validate(o), InputError);
  o.tf_ratio = 0.5;
  EXPECT_NO_THROW(validate(o));
  EXPECT_THROW(parse_mechanisms("none,bogus", "--mechanisms"), InputError);
  EXPECT_EQ(parse_mechanisms("all", "--mechanisms").size(), 4u);
  EXPECT_EQ(parse_mechanisms("digital,none", "--mechanisms"),
            (std::vector<Mechanism>{Mechanism::Digital, Mechanism::None}));
}

TEST(SweepPoints, TheoryAndSeriesAgreeWithAnalyseAndTheClosedForms) {
  SweepOptions o;
  o.zetas = {0.1, 0.5};
  o.aTs = {0.01, 0.1};
  o.measure = false;
  const auto pts = run_sweep(o);
  ASSERT_EQ(pts.size(), 2u * 2u * 4u);
  // Order: zeta, then aT, then mechanism.
  EXPECT_EQ(pts[0].zeta, 0.1);
  EXPECT_EQ(pts[0].aT, 0.01);
  EXPECT_EQ(pts[0].mechanism, Mechanism::None);
  EXPECT_EQ(pts[3].mechanism, Mechanism::Digital);
  EXPECT_EQ(pts[4].aT, 0.1);
  EXPECT_EQ(pts[8].zeta, 0.5);
  for (const auto& p : pts) {
    const TheoryResult t = analyze(make_mechanism_loop(o.a, p.zeta, p.aT, p.mechanism, 0.5));
    EXPECT_EQ(p.stable, t.stable);
    EXPECT_DOUBLE_EQ(p.max_abs_root, t.max_abs_root);
    EXPECT_NEAR(p.exact_freq_err_pct, 100 * (t.figures.freq_ratio - 1), 1e-9);
    EXPECT_NEAR(p.exact_zeta_err, t.figures.zeta_hat - p.zeta, 1e-12);
    EXPECT_EQ(p.measured_status, "skipped");
    EXPECT_TRUE(std::isnan(p.measured_freq_err_pct));
    switch (p.mechanism) {
      case Mechanism::None:
        EXPECT_EQ(p.series_source, "series 3.3/3.4");
        EXPECT_NEAR(p.series_freq_err_pct,
                    100 * (closed_forms::series_freq_ratio_no_update(p.zeta, p.aT) - 1), 1e-12);
        EXPECT_NEAR(p.series_zeta_err, closed_forms::series_zeta_hat_no_update(p.zeta, p.aT) - p.zeta, 1e-12);
        break;
      case Mechanism::Analog:
        EXPECT_EQ(p.series_source, "series 4.1/4.2");
        EXPECT_NEAR(p.series_zeta_err, closed_forms::series_zeta_hat_update(p.zeta, p.aT) - p.zeta, 1e-12);
        break;
      default:
        EXPECT_EQ(p.series_source, "");
        EXPECT_TRUE(std::isnan(p.series_freq_err_pct));
    }
  }
  // The paper's example, zeta = 0.2, aT = 0.1 (NOTES.md): +3.8 % and zeta_hat 0.129.
  const SweepPoint ex = sweep_point(0.2, 0.1, Mechanism::None, o);
  EXPECT_NEAR(ex.exact_freq_err_pct, 3.8, 0.1);
  EXPECT_NEAR(ex.exact_zeta_err, 0.129 - 0.2, 2e-3);
}

TEST(SweepPoints, TfRatioChangesOnlyTheFilteredMechanism) {
  SweepOptions a, b;
  a.measure = b.measure = false;
  b.tf_ratio = 1.0;
  EXPECT_NE(sweep_point(0.2, 0.1, Mechanism::Filtered, a).exact_zeta_err,
            sweep_point(0.2, 0.1, Mechanism::Filtered, b).exact_zeta_err);
  EXPECT_EQ(sweep_point(0.2, 0.1, Mechanism::Analog, a).exact_zeta_err,
            sweep_point(0.2, 0.1, Mechanism::Analog, b).exact_zeta_err);
}

TEST(SweepMeasured, MeasuredPointsMatchTheExactTheoryToOneMillionth) {
  SweepOptions o;
  o.zetas = {0.1, 0.5};
  o.aTs = {0.02, 0.1};
  o.measure = true;
  const auto pts = run_sweep(o);
  int checked = 0;
  for (const auto& p : pts) {
    const std::string what = std::string(to_string(p.mechanism)) + " zeta " + std::to_string(p.zeta) +
                             " aT " + std::to_string(p.aT);
    ASSERT_TRUE(p.stable) << what;
    ASSERT_EQ(p.measured_status, "ok") << what << ": " << p.measured_message;
    const double fr_m = 1 + p.measured_freq_err_pct / 100, fr_t = 1 + p.exact_freq_err_pct / 100;
    EXPECT_LE(std::abs(fr_m / fr_t - 1), 1e-6) << what;
    EXPECT_LE(std::abs(p.measured_zeta_err - p.exact_zeta_err), 1e-6) << what;
    EXPECT_GE(p.measured_freq_err_pct_unc, 0) << what;
    EXPECT_LT(p.measured_freq_err_pct_unc, 1e-3) << what;  // noise-free: a tiny uncertainty
    ++checked;
  }
  EXPECT_EQ(checked, 16);
}

TEST(SweepMeasured, UnstablePointIsReportedUnstableNotFitted) {
  SweepOptions o;
  const SweepPoint p = sweep_point(0.2, 1.2, Mechanism::None, o);
  EXPECT_FALSE(p.stable);
  EXPECT_GT(p.max_abs_root, 1);
  EXPECT_EQ(p.measured_status, "unstable");
  EXPECT_TRUE(std::isnan(p.measured_zeta_err));
}

TEST(SweepMeasured, SplitPairAndOverdampedPointsHaveNoFigures) {
  SweepOptions o;
  // No updating at zeta 0.95, aT 0.1: the hybrid loop's pair has split into real roots.
  const SweepPoint split = sweep_point(0.95, 0.1, Mechanism::None, o);
  EXPECT_TRUE(split.stable);
  EXPECT_FALSE(split.exact_oscillatory);
  EXPECT_TRUE(split.exact_split);
  EXPECT_TRUE(std::isnan(split.exact_freq_err_pct));
  // The damping figure is the slower real root's: -ln z1 / (a T).
  ASSERT_EQ(split.exact_real_roots.size(), 2u);
  EXPECT_GT(split.exact_real_roots[0].z, split.exact_real_roots[1].z);
  EXPECT_NEAR(split.exact_zeta_err + 0.95, -std::log(split.exact_real_roots[0].z) / 0.1, 1e-12);
  EXPECT_EQ(split.measured_status, "real-mode");
  EXPECT_TRUE(std::isnan(split.measured_zeta_err));
  // With analog updating the pair is still complex and measured.
  const SweepPoint upd = sweep_point(0.95, 0.1, Mechanism::Analog, o);
  EXPECT_TRUE(upd.exact_oscillatory);
  EXPECT_EQ(upd.measured_status, "ok");
  // zeta >= 1: no oscillatory pair in the ideal loop; nothing is run.
  const SweepPoint over = sweep_point(1.2, 0.1, Mechanism::None, o);
  EXPECT_FALSE(over.exact_oscillatory);
  EXPECT_EQ(over.measured_status, "skipped");
  EXPECT_NE(over.measured_message.find("zeta >= 1"), std::string::npos);
}

TEST(SweepMeasured, ThreadCountDoesNotChangeTheResults) {
  SweepOptions o;
  o.zetas = {0.2, 0.7};
  o.aTs = {0.05};
  o.threads = 1;
  std::size_t calls = 0, last = 0;
  o.progress = [&](std::size_t done, std::size_t total) {
    ++calls;
    last = done;
    EXPECT_EQ(total, 8u);
  };
  const auto one = run_sweep(o);
  EXPECT_EQ(calls, 8u);
  EXPECT_EQ(last, 8u);
  o.threads = 3;
  o.progress = nullptr;
  const auto three = run_sweep(o);
  ASSERT_EQ(one.size(), three.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].mechanism, three[i].mechanism);
    EXPECT_EQ(one[i].exact_zeta_err, three[i].exact_zeta_err);
    EXPECT_EQ(one[i].measured_zeta_err, three[i].measured_zeta_err);
  }
}

TEST(SweepCsv, ColumnsRowsAndEmptyCells) {
  SweepOptions o;
  o.zetas = {0.2, 0.4};
  o.aTs = {0.1};
  o.measure = false;
  std::ostringstream os;
  write_sweep_csv(os, run_sweep(o));
  const auto lines = lines_of(os.str());
  ASSERT_EQ(lines.size(), 1u + 2 * 4);
  EXPECT_EQ(lines[0],
            "zeta,aT,frames_per_radian,mechanism,stable,max_abs_root,exact_freq_err_pct,exact_zeta_err,"
            "series_freq_err_pct,"
            "series_zeta_err,measured_freq_err_pct,measured_zeta_err,measured_freq_err_pct_unc,measured_zeta_"
            "err_unc,"
            "measured_status");
  EXPECT_EQ(cells_of(lines[0]).size(), sweep_csv_columns().size());
  for (std::size_t i = 1; i < lines.size(); ++i)
    EXPECT_EQ(cells_of(lines[i]).size(), sweep_csv_columns().size()) << lines[i];
  const auto none = cells_of(lines[1]);
  EXPECT_EQ(none[0], "0.2");
  EXPECT_EQ(none[1], "0.1");
  EXPECT_EQ(none[2], "10");
  EXPECT_EQ(none[3], "none");
  EXPECT_EQ(none[4], "true");
  EXPECT_FALSE(none[8].empty());  // series 3.3
  EXPECT_TRUE(none[10].empty());  // not measured
  EXPECT_EQ(none[14], "skipped");
  const auto filtered = cells_of(lines[3]);
  EXPECT_EQ(filtered[3], "filtered");
  EXPECT_TRUE(filtered[8].empty());  // no series for the filtered derivative
  EXPECT_FALSE(filtered[6].empty());
}

TEST(SweepJson, StableKeys) {
  SweepOptions o;
  o.zetas = {0.2};
  o.aTs = {0.1};
  o.mechanisms = {Mechanism::None, Mechanism::Digital};
  o.measure = true;
  const auto j = sweep_json(o, run_sweep(o));
  EXPECT_EQ(j["sweep"]["mechanisms"], nlohmann::json({"none", "digital"}));
  EXPECT_EQ(j["sweep"]["integrator"], "exact");
  ASSERT_EQ(j["points"].size(), 2u);
  const auto& p = j["points"][0];
  for (const char* k : {"zeta", "aT", "frames_per_radian", "mechanism", "stable", "max_abs_root", "exact",
                        "series", "measured"})
    EXPECT_TRUE(p.contains(k)) << k;
  EXPECT_TRUE(p["exact"].contains("freq_err_pct"));
  EXPECT_TRUE(p["series"].contains("zeta_err"));
  EXPECT_EQ(p["measured"]["status"], "ok");
  EXPECT_TRUE(p["measured"]["fit_resolution"].contains("freq_err_pct"));
  EXPECT_TRUE(j["points"][1]["series"].is_null());
}

// ---- End to end through the binary.

TEST(SweepCli, CsvToStdoutTheoryOnly) {
  const auto r = run_cli("sweep --zeta 0.1:0.3:0.1 --aT 0.1 --no-measure --csv - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u + 3 * 4);
  EXPECT_EQ(lines[0].rfind("zeta,aT,frames_per_radian,mechanism,stable,max_abs_root,exact_freq_err_pct", 0),
            0u);
  EXPECT_EQ(r.err, "");  // no progress bar when stderr is not a tty
}

TEST(SweepCli, JsonAndTableWithMeasurement) {
  const auto r = run_cli("sweep --zeta 0.2 --aT 0.01,0.1 --mechanisms none,analog --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["points"].size(), 4u);
  for (const auto& p : j["points"]) {
    EXPECT_EQ(p["measured"]["status"], "ok");
    EXPECT_NEAR(p["measured"]["zeta_err"].get<double>(), p["exact"]["zeta_err"].get<double>(), 1e-6);
  }
  EXPECT_NE(r.err.find("freq%exact"), std::string::npos) << r.err;  // the table went to stderr
}

TEST(SweepCli, CvodeIntegratorOnOnePoint) {
  const auto r = run_cli("sweep --zeta 0.2 --aT 0.1 --mechanisms analog --integrator cvode --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sweep"]["integrator"], "cvode");
  const auto& p = j["points"][0];
  EXPECT_NEAR(p["measured"]["zeta_err"].get<double>(), p["exact"]["zeta_err"].get<double>(), 1e-6);
}

TEST(SweepCli, BadInputExitsTwoWithOneLineNamingTheFlag) {
  struct Case {
    const char* args;
    const char* flag;
  };
  for (const Case& c : {Case{"--zeta 0.1:0.2", "--zeta"}, Case{"--zeta 0:1:0", "--zeta"},
                        Case{"--zeta=-0.1", "--zeta"}, Case{"--aT 0", "--aT"}, Case{"--aT=-0.1", "--aT"},
                        Case{"--aT 0.1:0.01:0.01", "--aT"}, Case{"--mechanisms none,bogus", "--mechanisms"},
                        Case{"--tf-ratio 0", "--tf-ratio"}, Case{"--integrator rk4", "--integrator"},
                        Case{"--threads 1.5", "--threads"}, Case{"--csv /nonexistent/dir/x.csv", "--csv"}}) {
    const auto r = run_cli(std::string("sweep --no-measure -q ") + c.args);
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.flag), std::string::npos) << c.args << ": " << r.err;
  }
}

TEST(SweepCli, PlotWithoutPythonNamesThePackage) {
  // No usable python3: the error names the Debian package, before any sweep work.
  const std::string svg = "/tmp/hybridsim-nopython-" + std::to_string(getpid()) + ".svg";
  const std::string cmd = std::string("env HYBRIDSIM_PYTHON=/nonexistent/python3 ") + HYBRIDSIM_CLI +
                          " sweep --zeta 0.2 --aT 0.1 --no-measure -q --plot " + svg + " 2>&1";
  FILE* f = popen(cmd.c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) out += buf;
  const int st = pclose(f);
  EXPECT_EQ(WEXITSTATUS(st), 1) << out;
  EXPECT_EQ(lines_of(out).size(), 1u) << out;
  EXPECT_NE(out.find("python3-matplotlib"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(svg));
}

TEST(SweepCli, PlotWritesAnSvg) {
  if (std::system("python3 -c 'import matplotlib' >/dev/null 2>&1") != 0 &&
      std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-matplotlib not installed";
  char tmpl[] = "/tmp/hybridsim-plot-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string svg = dir + "/fig.svg", csv = dir + "/fig.csv";
  const auto r = run_cli("sweep --zeta 0.1:0.5:0.2 --aT 0.1 -q --csv " + csv + " --plot " + svg);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string text = slurp(svg);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_EQ(lines_of(slurp(csv)).size(), 1u + 3 * 4);
  std::filesystem::remove_all(dir);
}

// The sweep's help says the errors do not depend on the frequency: the exact errors at
// 50 Hz and 1 kHz are those at 1 Hz to 1e-10 relative, and so are the measured ones to
// the measurement's own accuracy.
TEST(SweepFrequency, ErrorsDoNotDependOnTheLoopFrequency) {
  SweepOptions one;
  one.zetas = {0.02, 0.2, 0.5, 0.9, 0.95};
  one.aTs = {0.01, 0.05, 0.1, 0.2, 0.3};
  one.measure = false;
  const auto base = run_sweep(one);
  for (double hz : {50.0, 1000.0, 20000.0}) {
    SweepOptions o = one;
    o.a = 2 * M_PI * hz;
    const auto pts = run_sweep(o);
    ASSERT_EQ(pts.size(), base.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      SCOPED_TRACE(std::to_string(hz) + " Hz, zeta " + std::to_string(pts[i].zeta) + " aT " +
                   std::to_string(pts[i].aT) + " " + to_string(pts[i].mechanism));
      EXPECT_EQ(pts[i].stable, base[i].stable);
      EXPECT_EQ(pts[i].exact_oscillatory, base[i].exact_oscillatory);
      EXPECT_EQ(pts[i].exact_split, base[i].exact_split);
      EXPECT_NEAR(pts[i].max_abs_root, base[i].max_abs_root, 1e-10 * base[i].max_abs_root);
      for (auto [got, want] : {std::pair{pts[i].exact_freq_ratio, base[i].exact_freq_ratio},
                               std::pair{pts[i].exact_zeta_hat, base[i].exact_zeta_hat}}) {
        EXPECT_EQ(std::isnan(got), std::isnan(want));
        if (!std::isnan(want)) EXPECT_NEAR(got, want, 1e-10 * std::abs(want));
      }
    }
  }
}

TEST(SweepFrequency, MeasuredErrorsAt50HzAreThoseAt1Hz) {
  SweepOptions one;
  one.zetas = {0.2, 0.7};
  one.aTs = {0.05, 0.1};
  SweepOptions fifty = one;
  fifty.a = 2 * M_PI * 50;
  const auto a = run_sweep(one), b = run_sweep(fifty);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(std::to_string(a[i].zeta) + " aT " + std::to_string(a[i].aT) + " " +
                 to_string(a[i].mechanism));
    EXPECT_EQ(a[i].measured_status, b[i].measured_status);
    if (a[i].measured_status != "ok") continue;
    EXPECT_NEAR(b[i].measured_zeta_err, a[i].measured_zeta_err, 1e-6);
    EXPECT_NEAR(b[i].measured_freq_err_pct, a[i].measured_freq_err_pct, 1e-4);
  }
}

TEST(SweepFrequency, CliCsvAt50HzEqualsTheOneAt1Hz) {
  const std::string args = " --zeta 0.2,0.9 --aT 0.05,0.2 --no-measure --csv - -q";
  const auto one = run_cli("sweep --freq 1Hz" + args), fifty = run_cli("sweep --freq 50Hz" + args);
  ASSERT_EQ(one.code, 0) << one.err;
  ASSERT_EQ(fifty.code, 0) << fifty.err;
  std::stringstream sa(one.out), sb(fifty.out);
  std::string la, lb;
  int rows = 0;
  while (std::getline(sa, la) && std::getline(sb, lb)) {
    const auto ca = cells_of(la), cb = cells_of(lb);
    ASSERT_EQ(ca.size(), cb.size());
    for (std::size_t k = 0; k < ca.size(); ++k) {
      if (ca[k] == cb[k]) continue;
      // Numbers printed to 17 digits may differ in the last few.
      const double x = std::stod(ca[k]), y = std::stod(cb[k]);
      EXPECT_NEAR(x, y, 1e-10 * std::max(1.0, std::abs(x))) << la << "\n" << lb;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 1 + 2 * 2 * 4);
}

// A pair split into real roots: CSV frequency cells empty, JSON oscillatory false,
// freq_ratio null and both real roots, the table a '-' and a legend.
TEST(SweepSplit, OneRepresentationInCsvJsonAndTable) {
  const std::string args = " --zeta 0.95 --aT 0.1 --mechanisms none --no-measure -q";
  const auto csv = run_cli("sweep" + args + " --csv -");
  ASSERT_EQ(csv.code, 0) << csv.err;
  std::stringstream ss(csv.out);
  std::string header, row;
  std::getline(ss, header);
  std::getline(ss, row);
  const auto h = cells_of(header), r = cells_of(row);
  ASSERT_EQ(h.size(), r.size());
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (h[k] == "exact_freq_err_pct") EXPECT_EQ(r[k], "");
    if (h[k] == "exact_zeta_err") EXPECT_NE(r[k], "");
  }
  const auto js = nlohmann::json::parse(run_cli("sweep" + args + " --json -").out);
  const auto& e = js["points"][0]["exact"];
  EXPECT_EQ(e["oscillatory"], false);
  EXPECT_TRUE(e["freq_ratio"].is_null());
  ASSERT_EQ(e["real_roots"].size(), 2u);
  EXPECT_GT(std::abs(e["real_roots"][0]["z"].get<double>()), std::abs(e["real_roots"][1]["z"].get<double>()));
  EXPECT_LT(e["real_roots"][0]["sigma"].get<double>(), 0);
  const auto table = run_cli("sweep --zeta 0.95 --aT 0.1 --mechanisms none --no-measure");
  EXPECT_NE(table.out.find("split into two real roots"), std::string::npos) << table.out;
}
