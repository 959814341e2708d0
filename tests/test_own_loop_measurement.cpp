// What run measures on a loop file is that loop's mode or says why not (issue 22, items
// 3, 5, 6, 8): each figure is checked against the exact discrete response computed here
// from the loop's own linearisation (written out by hand), not through the product.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/analysis/mode_fit.hpp"

namespace own_loop_measurement {

using cd = std::complex<double>;

std::string write_text(const std::string& name, const std::string& text) {
  const auto d = std::filesystem::temp_directory_path() / "hybridsim-own-loops-test";
  std::filesystem::create_directories(d);
  const std::string path = (d / name).string();
  std::ofstream(path) << text;
  return path;
}

/// The frame roots of x' = A x + B u with u held from a sample one frame old (sample-hold,
/// DAC delay = T, no updating): the state (x_n, u_n) maps by [[Phi, Gamma], [K, 0]], where
/// u_{n+1} = K x_n is the tables' linear response to the sampled states.
std::vector<cd> frame_roots(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& K,
                            double T) {
  const long n = A.rows(), m = B.cols();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = A * T;
  aug.topRightCorner(n, m) = B * T;
  const Eigen::MatrixXd e = aug.exp();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = e.topLeftCorner(n, n);
  M.topRightCorner(n, m) = e.topRightCorner(n, m);
  M.bottomLeftCorner(m, n) = K;
  Eigen::EigenSolver<Eigen::MatrixXd> es(M);
  std::vector<cd> z;
  for (long i = 0; i < es.eigenvalues().size(); ++i) z.push_back(es.eigenvalues()(i));
  return z;
}

/// The frame root nearest e^{s T}, as s^ = ln z / T (Im >= 0).
cd hybrid_root(const std::vector<cd>& z, cd s, double T) {
  const cd target = std::exp(s * T);
  cd best = z.at(0);
  for (const cd& w : z)
    if (std::abs(w - target) < std::abs(best - target)) best = w;
  const cd sh = std::log(best) / T;
  return {sh.real(), std::abs(sh.imag())};
}

/// The continuous root of A + B K nearest `guess`.
cd continuous_root(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& K, cd guess) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(A + B * K);
  cd best = es.eigenvalues()(0);
  for (long i = 0; i < es.eigenvalues().size(); ++i)
    if (std::abs(es.eigenvalues()(i) - guess) < std::abs(best - guess)) best = es.eigenvalues()(i);
  return best;
}

// The pendulum th'' = -c w - g sin(th) + d + K(w), K = -w/20 from the table, its
// equilibrium sin(th0) = d/g, started at th0 + perturb (trim.perturb) or at `initial`.
std::string pendulum(double d, const std::string& start) {
  return R"({"name": "pendulum-op", "states": [{"name": "th", "initial": 0.2}, {"name": "w"}],
  "parameters": {"c": 0.4, "g": 9.81, "d": )" +
         std::to_string(d) + R"(},
  "equations": {"th": "w", "w": "-c*w - g*sin(th) + d + K"},
  "channels": [{"name": "thdeg", "reads": "180/_pi*th"}, {"name": "w", "state": "w"}],
  "functions": [{"name": "K", "table": {"name": "K", "inputs": ["thdeg", "w"],
     "breakpoints": [[-180, 0, 180], [-20, 0, 20]],
     "values": [[1, 0, -1], [1, 0, -1], [1, 0, -1]], "extrapolation": "linear"}}])" +
         start + "}";
}

struct PendulumRef {
  cd s;       // continuous root
  cd hybrid;  // exact frame root at T, as s^
};
PendulumRef pendulum_ref(double d, double T) {
  const double c = 0.4, g = 9.81, th0 = std::asin(d / g);
  Eigen::MatrixXd A(2, 2), B(2, 1), K(1, 2);
  A << 0, 1, -g * std::cos(th0), -c;
  B << 0, 1;
  K << 0, -1.0 / 20;
  PendulumRef r;
  r.s = continuous_root(A, B, K, cd(-0.2, 3));
  r.hybrid = hybrid_root(frame_roots(A, B, K, T), r.s, T);
  return r;
}

nlohmann::json run_json(const std::string& args, int expect_code = 0) {
  const auto r = run_cli("run --clock virtual --no-lcm -q --json - " + args);
  EXPECT_EQ(r.code, expect_code) << r.err;
  return nlohmann::json::parse(r.out);
}

TEST(MeasuredOwnLoops, ASmallDeviationAroundANonZeroOperatingPointIsMeasuredTo1e6) {
  // th0 = asin(2/9.81) = 0.205: a deviation of 1e-5 of it. CVODE's tolerances are scaled to
  // the deviation; the measured root matches the exact frame root to 1e-6 relative.
  const double T = 0.01;
  const PendulumRef ref = pendulum_ref(2.0, T);
  for (double dev : {1e-5, 1e-3}) {
    std::ostringstream start;
    start << R"(, "trim": {"perturb": {"th": )" << dev << "}}";
    const std::string path = write_text("pend-op.json", pendulum(2.0, start.str()));
    const auto j = run_json("--loop " + path + " --frame 10ms --duration 20s");
    const auto& m = j["measured"];
    ASSERT_TRUE(m["ok"].get<bool>()) << m.dump();
    EXPECT_NEAR(m["sigma"].get<double>() / ref.hybrid.real(), 1.0, 1e-6) << dev << " " << m.dump();
    EXPECT_NEAR(m["omega"].get<double>() / ref.hybrid.imag(), 1.0, 1e-6) << dev << " " << m.dump();
    // The reported resolution covers the difference from the exact root.
    const double a = std::abs(ref.s);
    EXPECT_LE(std::abs(m["zeta_hat"].get<double>() - (-ref.hybrid.real() / a)),
              std::max(3 * m["fit_resolution"]["zeta_hat"].get<double>(), 1e-7))
        << m.dump();
  }
}

TEST(MeasuredOwnLoops, ARunStartsAtTheStatesInitialValuesAndSaysSo) {
  // No trim.perturb: the run starts at "initial": 0.2 (th) although the trim is th0 = 0.
  const std::string path = write_text("pend-initial.json", pendulum(0.0, ""));
  const std::string csv = write_text("pend-initial.csv", "");
  const auto r =
      run_cli("run --clock virtual --no-lcm --loop " + path + " --frame 10ms --duration 10s --csv " + csv);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("  start: the states' initial values: th = 0.2, w = 0\n"), std::string::npos) << r.out;
  // The CSV's first frame: thdeg = 180/pi * 0.2.
  std::ifstream f(csv);
  std::string header, first;
  std::getline(f, header);
  std::getline(f, first);
  std::vector<std::string> names, values;
  for (std::stringstream hs(header); std::getline(hs, names.emplace_back(), ',');) {
  }
  for (std::stringstream vs(first); std::getline(vs, values.emplace_back(), ',');) {
  }
  std::size_t col = 0;
  while (col < names.size() && names[col].find("thdeg") == std::string::npos) ++col;
  ASSERT_LT(col, values.size()) << header;
  EXPECT_NEAR(std::stod(values[col]), 0.2 * 180 / M_PI, 1e-9) << header << "\n" << first;
}

TEST(MeasuredOwnLoops, ARunAtRestSaysThereIsNothingToMeasure) {
  std::string text = pendulum(0.0, "");
  text.replace(text.find(R"("initial": 0.2)"), 14, R"("initial": 0.0)");
  const auto j = run_json("--loop " + write_text("pend-rest.json", text) + " --frame 10ms --duration 5s");
  const auto& m = j["measured"];
  EXPECT_FALSE(m["ok"].get<bool>());
  EXPECT_EQ(m["message"].get<std::string>().rfind("nothing to measure", 0), 0u) << m.dump();
}

// The 3-state loop of issue 22: x' = v, v' = -0.6 v - 4 sin(x) + 2 a, a' = (U - a)/0.05,
// U = e + 0.1 v (a table of the error e = -x and v). Around 0: a pair and a fast real
// mode of the actuator.
std::string three_state(double x0, double a0) {
  std::ostringstream os;
  os << R"({"name": "three-state", "states": [{"name": "x", "initial": )" << x0
     << R"(}, {"name": "v"}, {"name": "a", "initial": )" << a0 << R"(}],
  "parameters": {"tau": 0.05},
  "equations": {"x": "v", "v": "-0.6*v - 4*sin(x) + 2*a", "a": "(U - a)/tau"},
  "channels": [{"name": "e", "reads": "-x"}, {"name": "v", "state": "v"}],
  "functions": [{"name": "U", "table": {"name": "U", "inputs": ["e", "v"],
     "breakpoints": [[-4, 0, 4], [-20, 0, 20]],
     "values": [[-6, -4, -2], [-2, 0, 2], [2, 4, 6]], "extrapolation": "linear"}}],
  "trim": {"at": {"x": 0, "v": 0, "a": 0}}})";
  return os.str();
}

struct ThreeRef {
  std::vector<cd> s;  // continuous roots, Im >= 0
  std::vector<cd> z;  // frame roots at T
};
ThreeRef three_ref(double T) {
  Eigen::MatrixXd A(3, 3), B(3, 1), K(1, 3);
  A << 0, 1, 0, -4, -0.6, 2, 0, 0, -20;
  B << 0, 0, 20;
  K << -1, 0.1, 0;  // U = e + 0.1 v with e = -x
  ThreeRef r;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A + B * K);
  for (long i = 0; i < 3; ++i)
    if (es.eigenvalues()(i).imag() >= 0) r.s.push_back(es.eigenvalues()(i));
  r.z = frame_roots(A, B, K, T);
  return r;
}

TEST(MeasuredOwnLoops, ModeNOfAFastRealModeIsThatModeOrSaysWhyNot) {
  const double T = 0.01;
  const ThreeRef ref = three_ref(T);
  ASSERT_EQ(ref.s.size(), 2u);  // a pair and a real root
  const cd fast = std::abs(ref.s[0].imag()) == 0 ? ref.s[0] : ref.s[1];
  const cd pair = std::abs(ref.s[0].imag()) == 0 ? ref.s[1] : ref.s[0];
  ASSERT_LT(fast.real(), -10);
  const cd fast_h = hybrid_root(ref.z, fast, T);
  // Excited through the actuator (a0), seen on v: measured, to 1e-6 of the exact root.
  const std::string path = write_text("three.json", three_state(0.0, 1e-4));
  const auto j = run_json("--loop " + path + " --frame 10ms --duration 10s --mode 2 --measure-channel v");
  const auto& m = j["measured"];
  ASSERT_TRUE(m["ok"].get<bool>()) << m.dump();
  EXPECT_FALSE(m["oscillatory"].get<bool>()) << m.dump();
  EXPECT_NEAR(m["sigma"].get<double>() / fast_h.real(), 1.0, 1e-6) << m.dump();
  // Where the mode barely shows (the error channel e = -x, two integrations from the
  // actuator, excited through x only), the answer is never the pair reported as mode 2.
  const auto j2 = run_json("--loop " + write_text("three-x.json", three_state(1e-4, 0.0)) +
                           " --frame 10ms --duration 10s --mode 2");
  const auto& m2 = j2["measured"];
  if (m2["ok"].get<bool>()) {
    EXPECT_NEAR(m2["sigma"].get<double>() / fast_h.real(), 1.0, 1e-3) << m2.dump();
    EXPECT_GT(std::abs(m2["sigma"].get<double>() - pair.real()), 1.0) << m2.dump();
  } else {
    EXPECT_NE(m2["message"].get<std::string>().find("is not seen in this record"), std::string::npos)
        << m2.dump();
  }
}

TEST(MeasuredOwnLoops, AShortRecordOfASlowlyGrowingPairIsDivergentNotAGlitch) {
  // 150 samples of a pair growing 1.0025 a sample, 63 samples a period, from its peak: the
  // last tenth (15 samples, a quarter period) can peak below the first tenth's.
  const double r = 1.0025, th = 2 * M_PI / 63;
  std::vector<double> y(150);
  for (std::size_t n = 0; n < y.size(); ++n) y[n] = std::pow(r, n) * std::cos(th * n);
  hybridsim::ModeFitOptions o;
  o.s_ideal = cd(-0.05, 1.0);
  const hybridsim::ModeFit f = hybridsim::fit_dominant_mode(y, 0.1, o);
  EXPECT_TRUE(f.divergent) << f.message;
  EXPECT_NEAR(f.sigma, std::log(r) / 0.1, 1e-6) << f.message;
  // The issue's run: max|z| 1.0025 over 150 frames exits 1, "diverging".
  const auto c = run_cli(
      "run --clock virtual --no-lcm -q --a 1.0 --zeta 0.05 --aT 0.09970370565652115 --integrator exact "
      "--duration 14.955555848478172s");
  EXPECT_EQ(c.code, 1) << c.err;
  EXPECT_NE(c.err.find("diverging"), std::string::npos) << c.err;
}

TEST(MeasuredOwnLoops, AnAmbiguousMeasurementNamesAnotherModeAsTheAlternative) {
  const auto j = run_json(
      "--a 1 --zeta 0.6 --frame 0.6s --dac-delay 0.18s --update --derivative filtered --tf 1.08s --duration "
      "120s");
  const auto& m = j["measured"];
  ASSERT_TRUE(m["ok"].get<bool>()) << m.dump();
  if (m["ambiguous"].get<bool>()) {
    const auto& alt = m["alternative"];
    const double ds = alt["sigma"].get<double>() - m["sigma"].get<double>();
    const double dw = alt["omega"].get<double>() - m["omega"].get<double>();
    EXPECT_GT(std::hypot(ds, dw), 1e-6 * std::hypot(m["sigma"].get<double>(), m["omega"].get<double>()))
        << m.dump();
  }
}

TEST(MeasuredOwnLoops, TheFrameThatLeftTheAdcRangeIsTheFirstInTheCsv) {
  const std::string csv = write_text("adc-range.csv", "");
  const auto r = run_cli("run --clock virtual --no-lcm --zeta 0.5 --aT 0.55 --integrator exact --csv " + csv);
  EXPECT_EQ(r.code, 1) << r.err;
  // The first frame whose ADC channel value (raw) exceeds the range of 10, read from the CSV.
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> names;
  for (std::stringstream hs(line); std::getline(hs, names.emplace_back(), ',');) {
  }
  std::vector<std::size_t> raw;
  std::size_t frame_col = names.size();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "frame") frame_col = i;
    if (names[i].size() > 4 && names[i].compare(names[i].size() - 4, 4, "_raw") == 0) raw.push_back(i);
  }
  ASSERT_FALSE(raw.empty()) << line;
  ASSERT_LT(frame_col, names.size()) << line;
  long first = -1;
  while (first < 0 && std::getline(f, line)) {
    std::vector<std::string> v;
    for (std::stringstream vs(line); std::getline(vs, v.emplace_back(), ',');) {
    }
    for (std::size_t c : raw)
      if (c < v.size() && !(std::abs(std::stod(v[c])) <= 10)) first = std::stol(v[frame_col]);
  }
  ASSERT_GE(first, 0);
  EXPECT_NE(r.out.find("it left the ADC range (+/-10) at frame " + std::to_string(first) + "\n"),
            std::string::npos)
      << r.out;
}

}  // namespace own_loop_measurement
