#pragma once
// Loop files the requirement and measurement tests write: the paper's loop at any zeta,
// and two coupled second-order systems (a 4-state loop with two well-separated pairs).
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace test_loops {

/// A linear table F = ka * first + kb * second on a 3 x 3 grid (exact under interpolation).
inline nlohmann::json linear_table(const std::string& name, const std::string& first,
                                   const std::string& second, double ka, double kb, double ra, double rb) {
  nlohmann::json values = nlohmann::json::array();
  for (double x : {-ra, 0.0, ra}) {
    nlohmann::json row = nlohmann::json::array();
    for (double v : {-rb, 0.0, rb}) row.push_back(ka * x + kb * v);
    values.push_back(row);
  }
  return {{"name", name},
          {"inputs", {first, second}},
          {"breakpoints", {{-ra, 0.0, ra}, {-rb, 0.0, rb}}},
          {"values", values},
          {"extrapolation", "linear"}};
}

/// The paper's loop x'' = -F(x, x') + f, F = a^2 x + 2 zeta a x' tabulated, as a loop file.
inline nlohmann::json paper_loop(double a, double zeta) {
  return {
      {"name", "paper-loop"},
      {"states", {{{"name", "x"}, {"initial", 1.0}}, {{"name", "xdot"}, {"initial", 0.0}}}},
      {"A", {{0, 1}, {0, 0}}},
      {"input", {{"xdot", 1}}},
      {"channels", {{{"name", "x"}, {"state", "x"}}, {{"name", "xdot"}, {"state", "xdot"}}}},
      {"functions",
       {{{"dac", {{"xdot", -1}}}, {"table", linear_table("F", "x", "xdot", a * a, 2 * zeta * a, 4, 25)}}}}};
}

/// Two second-order systems (a1, z1) and (a2, z2), their springs and dampers generated
/// digitally (one table each), coupled in the analog patch: v1' += c1 x2, v2' += c2 x1.
struct Coupled {
  double a1 = 2 * M_PI * 1.0, z1 = 0.2;
  double a2 = 2 * M_PI * 12.0, z2 = 0.3;
  double c1 = 4.0, c2 = 40.0;
  double x1_0 = 1.0, x2_0 = 0.5;
};
inline nlohmann::json coupled_loop(const Coupled& c) {
  return {{"name", "coupled"},
          {"states",
           {{{"name", "x1"}, {"initial", c.x1_0}},
            {{"name", "v1"}, {"initial", 0.0}},
            {{"name", "x2"}, {"initial", c.x2_0}},
            {{"name", "v2"}, {"initial", 0.0}}}},
          {"A", {{0, 1, 0, 0}, {0, 0, c.c1, 0}, {0, 0, 0, 1}, {c.c2, 0, 0, 0}}},
          {"channels",
           {{{"name", "x1"}, {"state", "x1"}},
            {{"name", "v1"}, {"state", "v1"}},
            {{"name", "x2"}, {"state", "x2"}},
            {{"name", "v2"}, {"state", "v2"}}}},
          {"functions",
           {{{"dac", {{"v1", -1}}},
             {"table", linear_table("F1", "x1", "v1", c.a1 * c.a1, 2 * c.z1 * c.a1, 4, 40)}},
            {{"dac", {{"v2", -1}}},
             {"table", linear_table("F2", "x2", "v2", c.a2 * c.a2, 2 * c.z2 * c.a2, 4, 400)}}}}};
}

/// Writes `j` to a file in the test's temporary directory and returns its path.
inline std::string write(const nlohmann::json& j, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << j.dump(2);
  return path;
}

}  // namespace test_loops
