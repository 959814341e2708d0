// Table loaders: CSV and JSON fixtures, round trips, and every error case with its
// message (file and line).
#include <gtest/gtest.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/table.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "error_of.hpp"

namespace hybridsim {
namespace {

using json = nlohmann::json;

const std::string kData = std::string(HYBRIDSIM_TEST_DATA) + "/tables";

std::string file_error(const std::string& path) {
  return error_of([&] { load_table_file(path); });
}
std::string csv_error(const std::string& text) {
  return error_of([&] { table_from_csv(text, "t.csv"); });
}
std::string json_error(const std::string& text) {
  return error_of([&] { table_from_json(json::parse(text), "t.json"); });
}

void expect_same(const FunctionTable& a, const FunctionTable& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.extrapolation(), b.extrapolation());
  ASSERT_EQ(a.inputs(), b.inputs());
  for (std::size_t k = 0; k < a.inputs(); ++k) {
    EXPECT_EQ(a.axes()[k].name, b.axes()[k].name);
    EXPECT_EQ(a.axes()[k].breakpoints, b.axes()[k].breakpoints);
    EXPECT_EQ(a.axes()[k].uniform, b.axes()[k].uniform);
  }
  EXPECT_EQ(a.values(), b.values());
}

/// A scratch directory for files written by the tests.
class TableIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("hybridsim_table_io_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::filesystem::path dir_;
};

std::string num(double v) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

std::string to_csv(const FunctionTable& t) {
  std::string s = "# name: " + t.name() + "\n# extrapolation: " + to_string(t.extrapolation()) + "\n";
  for (const auto& a : t.axes()) s += a.name + ",";
  s += "out\n";
  const std::size_t d = t.inputs();
  for (std::size_t k = 0; k < t.values().size(); ++k) {
    std::size_t rest = k;
    std::vector<double> x(d);
    for (std::size_t a = d; a-- > 0;) {
      const auto& bp = t.axes()[a].breakpoints;
      x[a] = bp[rest % bp.size()];
      rest /= bp.size();
    }
    for (double v : x) s += num(v) + ",";
    s += num(t.values()[k]) + "\n";
  }
  return s;
}

json to_json(const FunctionTable& t, bool nested) {
  json j;
  j["name"] = t.name();
  j["extrapolation"] = to_string(t.extrapolation());
  j["inputs"] = json::array();
  j["breakpoints"] = json::array();
  for (const auto& a : t.axes()) {
    j["inputs"].push_back(a.name);
    j["breakpoints"].push_back(a.breakpoints);
  }
  if (!nested) {
    j["values"] = t.values();
    return j;
  }
  std::size_t pos = 0;
  std::function<json(std::size_t)> build = [&](std::size_t level) -> json {
    if (level == t.inputs()) return t.values()[pos++];
    json arr = json::array();
    for (std::size_t i = 0; i < t.axes()[level].breakpoints.size(); ++i) arr.push_back(build(level + 1));
    return arr;
  };
  j["values"] = build(0);
  return j;
}

FunctionTable random_table(std::mt19937_64& rng, std::size_t d) {
  std::uniform_real_distribution<double> w(0.01, 3.0), v(-1e3, 1e3);
  std::uniform_int_distribution<int> n(2, 6);
  const char* names[4] = {"x", "xdot", "u", "t"};
  std::vector<TableAxis> axes(d);
  std::size_t count = 1;
  for (std::size_t a = 0; a < d; ++a) {
    axes[a].name = names[a];
    double x = v(rng) / 10.0;
    const int m = n(rng);
    for (int i = 0; i < m; ++i) {
      axes[a].breakpoints.push_back(x);
      x += w(rng);
    }
    count *= axes[a].breakpoints.size();
  }
  std::vector<double> values(count);
  for (double& y : values) y = v(rng) / 7.0;
  return FunctionTable("R" + std::to_string(d), std::move(axes), std::move(values),
                       rng() % 2 ? Extrapolation::Linear : Extrapolation::Clamp);
}

// ---------------------------------------------------------------------------------------
// Fixtures

TEST_F(TableIoTest, LoadsCsvFixture) {
  const FunctionTable t = load_table_file(kData + "/F2.csv");
  EXPECT_EQ(t.name(), "F");
  EXPECT_EQ(t.extrapolation(), Extrapolation::Clamp);
  ASSERT_EQ(t.inputs(), 2u);
  EXPECT_EQ(t.axes()[0].name, "x");
  EXPECT_EQ(t.axes()[1].name, "xdot");
  EXPECT_EQ(t.axes()[0].breakpoints, (std::vector<double>{-1, 0, 0.5, 2}));
  EXPECT_EQ(t.axes()[1].breakpoints, (std::vector<double>{-2, 0, 2}));
  EXPECT_FALSE(t.axes()[0].uniform);
  EXPECT_TRUE(t.axes()[1].uniform);
  // F = 1.5 x xdot - 0.25 x + 0.5 xdot^2 - 1 at the grid points.
  for (double x : t.axes()[0].breakpoints) {
    for (double v : t.axes()[1].breakpoints) {
      const double in[2] = {x, v};
      EXPECT_EQ(t.evaluate(in), 1.5 * x * v - 0.25 * x + 0.5 * v * v - 1.0);
    }
  }
  const double mid[2] = {0.25, 1.0};  // bilinear between the grid points
  EXPECT_DOUBLE_EQ(t.evaluate(mid), 0.25 * (-1.0 + 1.0 - 1.125 + 2.375) + 0.0);
}

TEST_F(TableIoTest, CsvAndJsonFixturesAgree) {
  const FunctionTable csv = load_table_file(kData + "/F2.csv");
  expect_same(csv, load_table_file(kData + "/F2.json"));
  expect_same(csv, load_table_file(kData + "/F2_nested.json"));
  const FunctionTable g = load_table_file(kData + "/G3.csv");
  EXPECT_EQ(g.name(), "G");
  EXPECT_EQ(g.extrapolation(), Extrapolation::Linear);
  EXPECT_EQ(g.inputs(), 3u);
  expect_same(g, load_table_file(kData + "/G3.json"));
  // G is multilinear: exact at any point, extrapolation included.
  const double p[3] = {1.7, -2.5, 47.0};
  EXPECT_NEAR(g.evaluate(p), 1 + 2 * p[0] - p[1] + 3 * p[0] * p[1] + 0.5 * p[0] * p[1] * p[2] - 0.01 * p[2],
              1e-11);
}

TEST_F(TableIoTest, RoundTripsThroughCsvAndJsonFiles) {
  std::mt19937_64 rng(31337);
  for (std::size_t d = 1; d <= 4; ++d) {
    for (int rep = 0; rep < 5; ++rep) {
      const FunctionTable t = random_table(rng, d);
      expect_same(t, load_table_file(write("r.csv", to_csv(t))));
      expect_same(t, load_table_file(write("r.json", to_json(t, false).dump(2))));
      expect_same(t, load_table_file(write("n.json", to_json(t, true).dump())));
      expect_same(t, table_from_json(to_json(t, true), "embedded"));
      expect_same(t, table_from_csv(to_csv(t), "text"));
    }
  }
}

TEST_F(TableIoTest, CsvToleratesWhitespaceCrlfBomSignsAndComments) {
  const std::string text =
      "\xEF\xBB\xBF# a comment\r\n"
      "   # Extrapolation:  Clamp  \r\n"
      "\r\n"
      "  x ,\ty , Out \r\n"
      "+0, -1e0, 1\r\n"
      "0 , 1, 2.5\r\n"
      "# between rows\r\n"
      "1.0, -1, -3\r\n"
      "1, +1, 4E-1";  // no final newline
  const FunctionTable t = table_from_csv(text, "t.csv");
  EXPECT_EQ(t.name(), "Out");  // defaults to the output column's name
  EXPECT_EQ(t.extrapolation(), Extrapolation::Clamp);
  EXPECT_EQ(t.axes()[0].name, "x");
  EXPECT_EQ(t.axes()[1].name, "y");
  EXPECT_EQ(t.axes()[1].breakpoints, (std::vector<double>{-1, 1}));
  EXPECT_EQ(t.values(), (std::vector<double>{1, 2.5, -3, 0.4}));
  // A table with no directives: linear extrapolation.
  EXPECT_EQ(table_from_csv("x,F\n0,0\n1,1\n", "t.csv").extrapolation(), Extrapolation::Linear);
}

TEST_F(TableIoTest, ExtensionChoosesTheFormat) {
  const std::string j = R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [2, 3]})";
  const FunctionTable t = load_table_file(write("upper.JSON", j));
  EXPECT_EQ(t.name(), "table");  // JSON "name" is optional
  EXPECT_EQ(t.values(), (std::vector<double>{2, 3}));
  EXPECT_EQ(load_table_file(write("table.txt", "x,F\n0,2\n1,3\n")).values(), t.values());
  // JSON text in a .csv file is read as CSV, and fails as such.
  const std::string p = write("wrong.csv", j);
  EXPECT_EQ(file_error(p), p + ":1: no data rows after the header");
}

TEST_F(TableIoTest, MalformedInputNeverCrashes) {
  // Random byte edits of valid files: every outcome is a table or an InputError.
  std::mt19937_64 rng(8080);
  for (const char* name : {"F2.csv", "G3.csv", "F2.json", "F2_nested.json"}) {
    std::ifstream in(kData + "/" + name, std::ios::binary);
    const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_FALSE(good.empty()) << name;
    const bool is_json = std::string(name).find(".json") != std::string::npos;
    const char alphabet[] = "0123456789.,-+eE#:\n\r []{}\"xnaif ";
    for (int k = 0; k < 300; ++k) {
      std::string text = good;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits && !text.empty(); ++e) {
        const std::size_t pos = rng() % text.size();
        switch (rng() % 3) {
          case 0:
            text[pos] = alphabet[rng() % (sizeof alphabet - 1)];
            break;
          case 1:
            text.erase(pos, 1 + rng() % 8);
            break;
          default:
            text.insert(pos, 1, alphabet[rng() % (sizeof alphabet - 1)]);
        }
      }
      // Through the file loader now and then (the JSON line numbers), else from text.
      const bool via_file = k % 10 == 0;
      const std::string path = via_file ? write(is_json ? "m.json" : "m.csv", text) : "m";
      try {
        FunctionTable t;
        if (via_file) {
          t = load_table_file(path);
        } else if (is_json) {
          json j;
          try {
            j = json::parse(text);
          } catch (const json::parse_error&) {
            continue;
          }
          t = table_from_json(j, path);
        } else {
          t = table_from_csv(text, path);
        }
        EXPECT_GE(t.inputs(), 1u);
      } catch (const InputError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// File errors

TEST_F(TableIoTest, MissingFileAndDirectory) {
  const std::string p = kData + "/bad/does_not_exist.csv";
  EXPECT_EQ(file_error(p), p + ": cannot open table file (No such file or directory)");
  EXPECT_EQ(file_error(kData), kData + ": is a directory, not a table file");
}

TEST_F(TableIoTest, CsvFileErrorsReportFileAndLine) {
  const std::string b = kData + "/bad/";
  struct Case {
    const char* file;
    const char* message;
  } cases[] = {
      {"empty.csv", ":1: empty file"},
      {"comments_only.csv",
       ":2: no header line (expected the input column names, then the output column name, "
       "e.g. 'x,xdot,F')"},
      {"numeric_header.csv",
       ":2: expected a header line naming the columns (e.g. 'x,xdot,F'), found '0,0,1'"},
      {"field_count.csv", ":3: expected 3 fields (x, xdot, F), found 2"},
      {"non_numeric.csv", ":3: column 'xdot': 'abc' is not a number"},
      {"nan.csv", ":4: column 'F': 'nan' is not finite"},
      {"inf.csv", ":3: column 'x': '1e999' is not finite"},
      {"not_increasing.csv",
       ":6: axis 'xdot' breakpoints not strictly increasing at index 3 (2.0 after 2.0)"},
      {"not_increasing_x.csv", ":6: axis 'x' breakpoints not strictly increasing at index 2 (0.5 after 1.0)"},
      {"out_of_order.csv", ":6: row out of grid order: expected xdot = 1.0 (breakpoint 1 of 3), found 2.0"},
      {"incomplete.csv", ":4: incomplete grid: found 3 rows, the 2 x 2 grid of (x, xdot) needs 4"},
      {"bad_extrapolation.csv", ":1: unknown extrapolation 'cubic' (expected 'linear' or 'clamp')"},
      {"one_breakpoint.csv",
       ":3: axis 'xdot' has only 1 breakpoint (0.0) before 'x' advances; need at least 2"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    EXPECT_EQ(file_error(b + c.file), b + c.file + c.message);
  }
}

TEST_F(TableIoTest, JsonFileErrorsReportFileAndLineOrPath) {
  const std::string b = kData + "/bad/";
  EXPECT_EQ(file_error(b + "empty.json"), b + "empty.json:1: empty file");
  const std::string parse = file_error(b + "parse_error.json");
  EXPECT_EQ(parse.rfind(b + "parse_error.json:4: invalid JSON: ", 0), 0u) << parse;
  EXPECT_EQ(parse.find('\n'), std::string::npos);
  EXPECT_EQ(parse.find("[json.exception"), std::string::npos) << parse;
  const std::string trunc = file_error(b + "truncated.json");
  EXPECT_EQ(trunc.rfind(b + "truncated.json:2: invalid JSON: ", 0), 0u) << trunc;
  EXPECT_EQ(file_error(b + "not_increasing.json"),
            b + "not_increasing.json: breakpoints[1][3]: not strictly increasing (2.0 after 2.0)");
  EXPECT_EQ(file_error(b + "value_count.json"),
            b + "value_count.json: values: expected 6 numbers (the 2 x 3 grid, flat row-major), "
                "found 5");
  EXPECT_EQ(file_error(b + "nested_shape.json"),
            b + "nested_shape.json: values[1]: expected an array of 3 (axis 'xdot'), found an "
                "array of 2");
}

// ---------------------------------------------------------------------------------------
// CSV text errors

TEST_F(TableIoTest, CsvHeaderErrors) {
  EXPECT_EQ(csv_error(""), "t.csv:1: empty file");
  EXPECT_EQ(csv_error("\n  \n\t\n"), "t.csv:1: empty file");
  EXPECT_EQ(csv_error("x,F\n"), "t.csv:1: no data rows after the header");
  EXPECT_EQ(csv_error("# c\nx,F\n# c\n"), "t.csv:2: no data rows after the header");
  EXPECT_EQ(csv_error("F\n0\n"),
            "t.csv:1: header needs at least one input column and the output column, found 'F'");
  EXPECT_EQ(csv_error("a,b,c,d,e,F\n"), "t.csv:1: header has 5 input columns (at most 4 are supported)");
  EXPECT_EQ(csv_error("x,x,F\n"), "t.csv:1: duplicate column name 'x' in header");
  EXPECT_EQ(csv_error("x,,F\n"), "t.csv:1: empty column name in header (column 2)");
  EXPECT_EQ(csv_error("x,1,F\n"),
            "t.csv:1: expected a header line naming the columns (e.g. 'x,xdot,F'), found 'x,1,F'");
  EXPECT_EQ(csv_error("# name: A\n# name: B\nx,F\n0,0\n1,1\n"), "t.csv:2: duplicate 'name' directive");
  EXPECT_EQ(csv_error("# name:\nx,F\n0,0\n1,1\n"), "t.csv:1: empty table name in 'name' directive");
  EXPECT_EQ(csv_error("# extrapolation: clamp\n# extrapolation: linear\nx,F\n"),
            "t.csv:2: duplicate 'extrapolation' directive");
  // The name directive names the table.
  EXPECT_EQ(table_from_csv("# name: Drag\nx,F\n0,0\n1,1\n", "t.csv").name(), "Drag");
}

TEST_F(TableIoTest, CsvRowErrors) {
  EXPECT_EQ(csv_error("x,F\n0,1\n0,2,3\n"), "t.csv:3: expected 2 fields (x, F), found 3");
  EXPECT_EQ(csv_error("x,F\n0,\n"), "t.csv:2: column 'F': empty field");
  EXPECT_EQ(csv_error("x,F\n0,1\n1,2x\n"), "t.csv:3: column 'F': '2x' is not a number");
  EXPECT_EQ(csv_error("x,F\n0,1\n1,++2\n"), "t.csv:3: column 'F': '++2' is not a number");
  EXPECT_EQ(csv_error("x,F\n0,1\n1,0x10\n"), "t.csv:3: column 'F': '0x10' is not a number");
  EXPECT_EQ(csv_error("x,F\n-inf,1\n"), "t.csv:2: column 'x': '-inf' is not finite");
  EXPECT_EQ(csv_error("x,F\n0,1\n1,NaN\n"), "t.csv:3: column 'F': 'NaN' is not finite");
  EXPECT_EQ(csv_error("x,F\n0,1\n1,-1e400\n"), "t.csv:3: column 'F': '-1e400' is not finite");
  // Underflow is not an error.
  EXPECT_EQ(table_from_csv("x,F\n0,1e-400\n1,1\n", "t.csv").values()[0], 0.0);
}

TEST_F(TableIoTest, CsvGridErrors) {
  // 1-D: a repeated or decreasing breakpoint, a single row.
  EXPECT_EQ(csv_error("x,F\n0,1\n0,2\n"),
            "t.csv:3: axis 'x' breakpoints not strictly increasing at index 1 (0.0 after 0.0)");
  EXPECT_EQ(csv_error("x,F\n0,1\n1,2\n0.5,3\n"),
            "t.csv:4: axis 'x' breakpoints not strictly increasing at index 2 (0.5 after 1.0)");
  EXPECT_EQ(csv_error("x,F\n0,1\n"), "t.csv:2: axis 'x' has only 1 breakpoint (0.0); need at least 2");
  // 2-D: the first axis never advances.
  EXPECT_EQ(csv_error("x,y,F\n0,0,0\n0,1,0\n0,2,0\n"),
            "t.csv:4: axis 'x' has only 1 breakpoint (0.0); need at least 2");
  // The first axis advances before the last one has run through its breakpoints.
  EXPECT_EQ(csv_error("x,y,F\n0,0,0\n0,1,0\n0,2,0\n1,0,0\n1,1,0\n2,0,0\n"),
            "t.csv:7: row out of grid order: 'x' changes before 'y' reaches its last breakpoint "
            "(expected x = 1.0, y = 2.0)");
  // The last axis does not restart.
  EXPECT_EQ(csv_error("x,y,F\n0,0,0\n0,1,0\n1,1,0\n"),
            "t.csv:4: row out of grid order: when 'x' advances, 'y' must restart at its first "
            "breakpoint 0.0, found 1.0");
  // The last axis runs past its last breakpoint.
  EXPECT_EQ(csv_error("x,y,F\n0,0,0\n0,1,0\n1,0,0\n1,1,0\n1,2,0\n"),
            "t.csv:6: row out of grid order: 'y' is already at its last breakpoint 1.0; the next "
            "row must advance 'x' and restart 'y' at 0.0, found y = 2.0");
  // A repeated row on a known axis.
  EXPECT_EQ(csv_error("x,y,F\n0,0,0\n0,1,0\n1,0,0\n1,0,0\n"),
            "t.csv:5: row out of grid order: expected y = 1.0 (breakpoint 1 of 2), found 0.0");
  // A wrong value on a known axis of a 3-D grid.
  EXPECT_EQ(csv_error("a,b,c,F\n"
                      "0,0,0,0\n0,0,1,0\n0,1,0,0\n0,1,1,0\n"
                      "1,0,0,0\n1,0,1,0\n1,1.5,0,0\n"),
            "t.csv:8: row out of grid order: expected b = 1.0 (breakpoint 1 of 2), found 1.5");
  // A middle axis that does not restart.
  EXPECT_EQ(csv_error("a,b,c,F\n"
                      "0,0,0,0\n0,0,1,0\n0,1,0,0\n0,1,1,0\n"
                      "1,1,0,0\n"),
            "t.csv:6: row out of grid order: when 'a' advances, 'b' must restart at its first "
            "breakpoint 0.0, found 1.0");
  // Too few rows.
  EXPECT_EQ(csv_error("a,b,c,F\n"
                      "0,0,0,0\n0,0,1,0\n0,1,0,0\n0,1,1,0\n"
                      "1,0,0,0\n1,0,1,0\n1,1,0,0\n"),
            "t.csv:8: incomplete grid: found 7 rows, the 2 x 2 x 2 grid of (a, b, c) needs 8");
  // And the full grid loads.
  const FunctionTable t = table_from_csv(
      "a,b,c,F\n0,0,0,0\n0,0,1,1\n0,1,0,2\n0,1,1,3\n1,0,0,4\n1,0,1,5\n1,1,0,6\n1,1,1,7\n", "t.csv");
  EXPECT_EQ(t.values(), (std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7}));
}

// ---------------------------------------------------------------------------------------
// JSON object errors

TEST_F(TableIoTest, JsonSchemaErrors) {
  EXPECT_EQ(json_error("[1, 2]"),
            "t.json: expected a JSON object with \"inputs\", \"breakpoints\" and \"values\", "
            "found an array");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]]})"), "t.json: missing key \"values\"");
  EXPECT_EQ(json_error(R"({"breakpoints": [[0, 1]], "values": [0, 1]})"), "t.json: missing key \"inputs\"");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "values": [0, 1]})"), "t.json: missing key \"breakpoints\"");
  EXPECT_EQ(
      json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1], "extrapolaton": "clamp"})"),
      "t.json: unknown key 'extrapolaton' (did you mean 'extrapolation'?) (expected name, inputs, "
      "breakpoints, "
      "values, extrapolation, description)");
  // Nothing near: no suggestion.
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1], "zzzzzzzzzz": 1})"),
            "t.json: unknown key 'zzzzzzzzzz' (expected name, inputs, breakpoints, values, extrapolation, "
            "description)");
  EXPECT_EQ(json_error(R"({"name": 3, "inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1]})"),
            "t.json: name: expected a non-empty string, found a number");
  EXPECT_EQ(json_error(R"({"inputs": [], "breakpoints": [], "values": []})"),
            "t.json: inputs: expected an array of 1 to 4 input names, found an array of 0");
  EXPECT_EQ(json_error(R"({"inputs": "x", "breakpoints": [[0, 1]], "values": [0, 1]})"),
            "t.json: inputs: expected an array of 1 to 4 input names, found a string");
  EXPECT_EQ(json_error(R"({"inputs": ["a","b","c","d","e"], "breakpoints": [], "values": []})"),
            "t.json: inputs: expected an array of 1 to 4 input names, found an array of 5");
  EXPECT_EQ(json_error(R"({"inputs": [1], "breakpoints": [[0, 1]], "values": [0, 1]})"),
            "t.json: inputs[0]: expected a non-empty string, found a number");
  EXPECT_EQ(json_error(R"({"inputs": ["x", "x"], "breakpoints": [[0, 1], [0, 1]], "values": [0, 1, 2, 3]})"),
            "t.json: inputs[1]: duplicate input name 'x'");
  EXPECT_EQ(json_error(R"({"inputs": ["x", "y"], "breakpoints": [[0, 1]], "values": [0, 1]})"),
            "t.json: breakpoints: expected 2 arrays (one per input), found an array of 1");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [0], "values": [0, 1]})"),
            "t.json: breakpoints[0]: expected an array of at least 2 numbers (axis 'x'), found a "
            "number");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0]], "values": [0]})"),
            "t.json: breakpoints[0]: expected an array of at least 2 numbers (axis 'x'), found an "
            "array of 1");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, "1"]], "values": [0, 1]})"),
            "t.json: breakpoints[0][1]: expected a number, found a string");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1, 0.5]], "values": [0, 1, 2]})"),
            "t.json: breakpoints[0][2]: not strictly increasing (0.5 after 1.0)");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": {"a": 1}})"),
            "t.json: values: expected an array of numbers, found an object");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, null]})"),
            "t.json: values[1]: expected a number, found null");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [[0], [1]]})"),
            "t.json: values[0]: expected a number, found an array");
  EXPECT_EQ(
      json_error(R"({"inputs": ["x", "y"], "breakpoints": [[0, 1], [0, 1]], "values": [[0, 1], [2, true]]})"),
      "t.json: values[1][1]: expected a number, found a boolean");
  EXPECT_EQ(
      json_error(
          R"({"inputs": ["x", "y"], "breakpoints": [[0, 1], [0, 1]], "values": [[0, 1], [2, 3], [4, 5]]})"),
      "t.json: values: expected an array of 2 (axis 'x'), found an array of 3");
  EXPECT_EQ(json_error(R"({"inputs": ["x", "y"], "breakpoints": [[0, 1], [0, 1]], "values": [[0, 1], 2]})"),
            "t.json: values[1]: expected an array of 2 (axis 'y'), found a number");
  EXPECT_EQ(
      json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1], "extrapolation": "cubic"})"),
      "t.json: extrapolation: unknown extrapolation 'cubic' (expected 'linear' or 'clamp')");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1], "extrapolation": 1})"),
            "t.json: extrapolation: expected \"linear\" or \"clamp\", found a number");
  EXPECT_EQ(json_error(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1], "description": 1})"),
            "t.json: description: expected a string, found a number");
  // Non-finite numbers can only come from a programmatically built object.
  json j = json::parse(R"({"inputs": ["x"], "breakpoints": [[0, 1]], "values": [0, 1]})");
  j["values"][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_of([&] { table_from_json(j, "loop.json: table"); }),
            "loop.json: table: values[0]: not finite (nan)");
  j["values"][0] = 0.0;
  j["breakpoints"][0][1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of([&] { table_from_json(j, "loop.json: table"); }),
            "loop.json: table: breakpoints[0][1]: not finite (inf)");
}

TEST_F(TableIoTest, JsonAcceptsIntegersAndDescription) {
  const FunctionTable t = table_from_json(json::parse(R"({"name": "K", "description": "gain", "inputs": ["u"],
                      "breakpoints": [[-10, 0, 10]], "values": [-5, 0, 5],
                      "extrapolation": "clamp"})"),
                                          "t.json");
  EXPECT_EQ(t.name(), "K");
  EXPECT_EQ(t.extrapolation(), Extrapolation::Clamp);
  const double u = 20.0;
  EXPECT_EQ(t.evaluate(&u), 5.0);
}

}  // namespace
}  // namespace hybridsim

TEST(TableIoText, AJsonNumberTooLargeForADoubleNamesTheFile) {
  // Found by fuzz_table_json: nlohmann throws out_of_range for 1e999 (not parse_error),
  // which escaped without a file name, or terminated the process.
  try {
    hybridsim::table_from_text(R"({"inputs": ["x"], "breakpoints": [[0, 1e999]], "values": [0, 1]})",
                               "big.json");
    ADD_FAILURE() << "accepted 1e999";
  } catch (const hybridsim::InputError& e) {
    EXPECT_STREQ(e.what(), "big.json: invalid JSON: number overflow parsing '1e999'");
  }
}
