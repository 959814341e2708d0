// Loading function tables from CSV and JSON files (formats in docs/tables.md).
#include "hybridsim/spec/table_io.hpp"
#include "hybridsim/spec/strict_json.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/json_keys.hpp"
#include "hybridsim/spec/input_file.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

using json = nlohmann::json;

std::string squote(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string_view trim(std::string_view s) {
  const char* ws = " \t\r\n\f\v";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

enum class NumParse { Ok, NotNumber, NotFinite };

/// Parses a whole field as a number (optional leading '+'); rejects trailing text.
NumParse parse_number(std::string_view s, double& out) {
  std::string_view body = s;
  if (!body.empty() && body.front() == '+') {
    body.remove_prefix(1);
    if (!body.empty() && (body.front() == '+' || body.front() == '-')) return NumParse::NotNumber;
  }
  if (body.empty()) return NumParse::NotNumber;
  const char* last = body.data() + body.size();
  const auto res = std::from_chars(body.data(), last, out);
  if (res.ptr != last || res.ec == std::errc::invalid_argument) return NumParse::NotNumber;
  if (res.ec == std::errc::result_out_of_range) {
    // Overflow (1e999) is not finite; underflow (1e-999) rounds to a tiny value or zero.
    out = std::strtod(std::string(body).c_str(), nullptr);
  }
  return std::isfinite(out) ? NumParse::Ok : NumParse::NotFinite;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(trim(line.substr(start)));
      return out;
    }
    out.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

std::string join_names(const std::vector<std::string>& names, std::size_t count) {
  std::string s;
  for (std::size_t k = 0; k < count; ++k) s += (k ? ", " : "") + names[k];
  return s;
}

std::string grid_text(const std::vector<std::size_t>& sizes) {
  std::string s;
  for (std::size_t k = 0; k < sizes.size(); ++k) s += (k ? " x " : "") + std::to_string(sizes[k]);
  return s;
}

// ---------------------------------------------------------------------------------------
// CSV

class CsvParser {
 public:
  CsvParser(const std::string& text, const std::string& origin) : text_(text), origin_(origin) {}

  FunctionTable parse() {
    std::size_t pos = 0;
    std::size_t line_no = 0;
    bool any_content = false;
    while (pos < text_.size()) {
      auto nl = text_.find('\n', pos);
      if (nl == std::string::npos) nl = text_.size();
      std::string_view line(text_.data() + pos, nl - pos);
      ++line_no;
      pos = nl + 1;
      if (line_no == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // BOM
      const std::string_view t = trim(line);
      if (t.empty()) continue;
      last_line_ = line_no;
      any_content = true;
      if (t.front() == '#') {
        directive(t.substr(1), line_no);
        continue;
      }
      if (names_.empty()) {
        header(t, line_no);
      } else {
        row(t, line_no);
      }
    }
    if (!any_content) fail(1, "empty file");
    if (names_.empty())
      fail(last_line_,
           "no header line (expected the input column names, then the output "
           "column name, e.g. 'x,xdot,F')");
    if (rows_ == 0) fail(header_line_, "no data rows after the header");
    return finish();
  }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& msg) const {
    throw InputError(origin_ + ":" + std::to_string(line) + ": " + msg);
  }

  void directive(std::string_view body, std::size_t line_no) {
    body = trim(body);
    const auto colon = body.find(':');
    if (colon == std::string_view::npos) return;
    const std::string key = lower(trim(body.substr(0, colon)));
    const std::string_view value = trim(body.substr(colon + 1));
    if (key == "name") {
      if (name_) fail(line_no, "duplicate 'name' directive");
      if (value.empty()) fail(line_no, "empty table name in 'name' directive");
      name_ = std::string(value);
    } else if (key == "extrapolation") {
      if (extrapolation_) fail(line_no, "duplicate 'extrapolation' directive");
      extrapolation_ = parse_extrapolation(std::string(value), origin_ + ":" + std::to_string(line_no));
    }
  }

  void header(std::string_view t, std::size_t line_no) {
    header_line_ = line_no;
    const auto fields = split_fields(t);
    // The count first: the duplicate check below is quadratic (300k columns took 52 s).
    if (fields.size() > FunctionTable::kMaxInputs + 1)
      fail(line_no,
           "header has " + std::to_string(fields.size() - 1) + " input columns (at most 4 are supported)");
    for (std::size_t k = 0; k < fields.size(); ++k) {
      double dummy;
      if (parse_number(fields[k], dummy) != NumParse::NotNumber)
        fail(line_no, "expected a header line naming the columns (e.g. 'x,xdot,F'), found " + squote(t));
      if (fields[k].empty())
        fail(line_no, "empty column name in header (column " + std::to_string(k + 1) + ")");
      for (std::size_t m = 0; m < k; ++m)
        if (fields[m] == fields[k])
          fail(line_no, "duplicate column name " + squote(fields[k]) + " in header");
    }
    if (fields.size() < 2)
      fail(line_no, "header needs at least one input column and the output column, found " + squote(t));
    for (auto f : fields) names_.emplace_back(f);
    d_ = names_.size() - 1;
    bp_.assign(d_, {});
    idx_.assign(d_, 0);
    closed_.assign(d_, false);
    prev_.assign(d_, 0.0);
    cur_.assign(d_, 0.0);
  }

  void row(std::string_view t, std::size_t line_no) {
    const auto fields = split_fields(t);
    if (fields.size() != names_.size())
      fail(line_no, "expected " + std::to_string(names_.size()) + " fields (" +
                        join_names(names_, names_.size()) + "), found " + std::to_string(fields.size()));
    double out = 0.0;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      double v;
      const std::string col = "column " + squote(names_[k]);
      if (fields[k].empty()) fail(line_no, col + ": empty field");
      switch (parse_number(fields[k], v)) {
        case NumParse::NotNumber:
          fail(line_no, col + ": " + squote(fields[k]) + " is not a number");
        case NumParse::NotFinite:
          fail(line_no, col + ": " + squote(fields[k]) + " is not finite");
        case NumParse::Ok:
          break;
      }
      if (k < d_) {
        cur_[k] = v;
      } else {
        out = v;
      }
    }
    if (rows_ == 0) {
      for (std::size_t k = 0; k < d_; ++k) bp_[k].push_back(cur_[k]);
    } else {
      step(line_no);
    }
    values_.push_back(out);
    prev_ = cur_;
    ++rows_;
    last_data_line_ = line_no;
  }

  std::string axis(std::size_t k) const { return "axis " + squote(names_[k]); }

  /// Advances the grid odometer to the current row (last axis fastest), discovering
  /// each axis' breakpoints on its first pass and checking them on every later one.
  void step(std::size_t line_no) {
    // The most significant axis whose value changed; none changed: the last one must.
    std::size_t ks = d_ - 1;
    for (std::size_t k = 0; k < d_; ++k) {
      if (cur_[k] != prev_[k]) {
        ks = k;
        break;
      }
    }
    // Axes faster than ks restart at their first breakpoint.
    for (std::size_t j = d_ - 1; j > ks; --j) {
      if (closed_[j]) {
        if (idx_[j] + 1 != bp_[j].size())
          fail(line_no, "row out of grid order: " + squote(names_[ks]) + " changes before " +
                            squote(names_[j]) + " reaches its last breakpoint (expected " + names_[ks] +
                            " = " + format_decimal(prev_[ks]) + ", " + names_[j] + " = " +
                            format_decimal(bp_[j][idx_[j] + 1]) + ")");
      } else {
        if (bp_[j].size() < 2)
          fail(line_no, axis(j) + " has only 1 breakpoint (" + format_decimal(bp_[j][0]) + ") before " +
                            squote(names_[ks]) + " advances; need at least 2");
        closed_[j] = true;
      }
      if (cur_[j] != bp_[j][0])
        fail(line_no, "row out of grid order: when " + squote(names_[ks]) + " advances, " +
                          squote(names_[j]) + " must restart at its first breakpoint " +
                          format_decimal(bp_[j][0]) + ", found " + format_decimal(cur_[j]));
      idx_[j] = 0;
    }
    // Axis ks advances by one breakpoint.
    auto& bp = bp_[ks];
    if (closed_[ks]) {
      if (idx_[ks] + 1 >= bp.size()) {
        std::string msg = "row out of grid order: " + squote(names_[ks]) +
                          " is already at its last breakpoint " + format_decimal(bp.back());
        if (ks > 0)
          msg += "; the next row must advance " + squote(names_[ks - 1]) + " and restart " +
                 squote(names_[ks]) + " at " + format_decimal(bp.front());
        fail(line_no, msg + ", found " + names_[ks] + " = " + format_decimal(cur_[ks]));
      }
      if (cur_[ks] != bp[idx_[ks] + 1])
        fail(line_no, "row out of grid order: expected " + names_[ks] + " = " +
                          format_decimal(bp[idx_[ks] + 1]) + " (breakpoint " + std::to_string(idx_[ks] + 1) +
                          " of " + std::to_string(bp.size()) + "), found " + format_decimal(cur_[ks]));
    } else {
      if (!(cur_[ks] > bp.back()))
        fail(line_no, axis(ks) + " breakpoints not strictly increasing at index " +
                          std::to_string(bp.size()) + " (" + format_decimal(cur_[ks]) + " after " +
                          format_decimal(bp.back()) + ")");
      bp.push_back(cur_[ks]);
    }
    ++idx_[ks];
  }

  FunctionTable finish() {
    std::vector<std::size_t> sizes(d_);
    for (std::size_t k = 0; k < d_; ++k) sizes[k] = bp_[k].size();
    for (std::size_t k = 0; k < d_; ++k) {
      if (closed_[k] && idx_[k] + 1 != sizes[k]) {
        std::size_t need = 1;
        for (auto n : sizes) need *= n;
        fail(last_data_line_, "incomplete grid: found " + std::to_string(rows_) + " rows, the " +
                                  grid_text(sizes) + " grid of (" + join_names(names_, d_) + ") needs " +
                                  std::to_string(need));
      }
    }
    for (std::size_t k = 0; k < d_; ++k) {
      if (sizes[k] < 2)
        fail(last_data_line_,
             axis(k) + " has only 1 breakpoint (" + format_decimal(bp_[k][0]) + "); need at least 2");
    }
    std::vector<TableAxis> axes(d_);
    for (std::size_t k = 0; k < d_; ++k) {
      axes[k].name = names_[k];
      axes[k].breakpoints = std::move(bp_[k]);
    }
    return FunctionTable(name_ ? *name_ : names_.back(), std::move(axes), std::move(values_),
                         extrapolation_ ? *extrapolation_ : Extrapolation::Linear, origin_);
  }

  const std::string& text_;
  const std::string& origin_;
  std::optional<std::string> name_;
  std::optional<Extrapolation> extrapolation_;
  std::vector<std::string> names_;  // inputs then output
  std::size_t d_ = 0;
  std::size_t header_line_ = 0, last_line_ = 0, last_data_line_ = 0;
  std::size_t rows_ = 0;
  std::vector<std::vector<double>> bp_;
  std::vector<std::size_t> idx_;
  std::vector<bool> closed_;
  std::vector<double> prev_, cur_;
  std::vector<double> values_;
};

// ---------------------------------------------------------------------------------------
// JSON

class JsonParser {
 public:
  explicit JsonParser(const std::string& origin) : origin_(origin) {}

  FunctionTable parse(const json& j) {
    if (!j.is_object())
      fail("", std::string("expected a JSON object with \"inputs\", \"breakpoints\" and "
                           "\"values\", found ") +
                   type_name(j));
    static const char* const kKeys[] = {"name",   "inputs",        "breakpoints",
                                        "values", "extrapolation", "description"};
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (std::find_if(std::begin(kKeys), std::end(kKeys), [&](const char* k) { return it.key() == k; }) ==
          std::end(kKeys)) {
        const std::string near =
            nearest_key(it.key(), std::vector<std::string>(std::begin(kKeys), std::end(kKeys)));
        fail("", "unknown key " + squote(it.key()) +
                     (near.empty() ? "" : " (did you mean " + squote(near) + "?)") +
                     " (expected name, inputs, breakpoints, values, extrapolation, "
                     "description)");
      }
    }
    std::string name = "table";
    if (auto it = j.find("name"); it != j.end()) {
      if (!it->is_string() || it->get_ref<const std::string&>().empty())
        fail("name", "expected a non-empty string, found " + type_name(*it));
      name = it->get<std::string>();
    }
    Extrapolation extrap = Extrapolation::Linear;
    if (auto it = j.find("extrapolation"); it != j.end()) {
      if (!it->is_string())
        fail("extrapolation", "expected \"linear\" or \"clamp\", found " + type_name(*it));
      extrap = parse_extrapolation(it->get<std::string>(), origin_ + ": extrapolation");
    }
    if (auto it = j.find("description"); it != j.end() && !it->is_string())
      fail("description", "expected a string, found " + type_name(*it));

    const json& inputs = require(j, "inputs");
    if (!inputs.is_array() || inputs.empty() || inputs.size() > FunctionTable::kMaxInputs)
      fail("inputs", "expected an array of 1 to 4 input names, found " + describe(inputs));
    std::vector<TableAxis> axes(inputs.size());
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      const json& n = inputs[k];
      const std::string path = "inputs[" + std::to_string(k) + "]";
      if (!n.is_string() || n.get_ref<const std::string&>().empty())
        fail(path, "expected a non-empty string, found " + type_name(n));
      axes[k].name = n.get<std::string>();
      for (std::size_t m = 0; m < k; ++m)
        if (axes[m].name == axes[k].name) fail(path, "duplicate input name " + squote(axes[k].name));
    }
    d_ = axes.size();

    const json& bps = require(j, "breakpoints");
    if (!bps.is_array() || bps.size() != d_)
      fail("breakpoints", "expected " + std::to_string(d_) + " array" + (d_ == 1 ? "" : "s") +
                              " (one per input), found " + describe(bps));
    std::size_t count = 1;
    bool overflow = false;
    for (std::size_t k = 0; k < d_; ++k) {
      const json& b = bps[k];
      const std::string path = "breakpoints[" + std::to_string(k) + "]";
      if (!b.is_array() || b.size() < 2)
        fail(path, "expected an array of at least 2 numbers (axis " + squote(axes[k].name) + "), found " +
                       describe(b));
      auto& out = axes[k].breakpoints;
      out.reserve(b.size());
      for (std::size_t i = 0; i < b.size(); ++i) {
        const std::string p = path + "[" + std::to_string(i) + "]";
        const double v = number(b[i], p);
        if (i > 0 && !(v > out.back()))
          fail(p, "not strictly increasing (" + format_decimal(v) + " after " + format_decimal(out.back()) +
                      ")");
        out.push_back(v);
      }
      sizes_.push_back(b.size());
      if (__builtin_mul_overflow(count, b.size(), &count)) overflow = true;
    }

    const json& vals = require(j, "values");
    std::vector<double> values;
    if (!vals.is_array()) fail("values", "expected an array of numbers, found " + type_name(vals));
    if (overflow) fail("breakpoints", "grid " + grid_text(sizes_) + " is too large");
    const bool nested = d_ > 1 && !vals.empty() && vals[0].is_array();
    if (nested) {
      values.reserve(count);
      nested_values(vals, 0, "values", axes, values);
    } else {
      if (vals.size() != count)
        fail("values", "expected " + std::to_string(count) + " numbers (the " + grid_text(sizes_) +
                           " grid, flat row-major), found " + std::to_string(vals.size()));
      values.reserve(count);
      for (std::size_t i = 0; i < vals.size(); ++i)
        values.push_back(number(vals[i], "values[" + std::to_string(i) + "]"));
    }
    return FunctionTable(std::move(name), std::move(axes), std::move(values), extrap, origin_);
  }

 private:
  [[noreturn]] void fail(const std::string& path, const std::string& msg) const {
    throw InputError(origin_ + ": " + (path.empty() ? "" : path + ": ") + msg);
  }

  static std::string type_name(const json& v) {
    if (v.is_number()) return "a number";
    if (v.is_string()) return "a string";
    if (v.is_array()) return "an array";
    if (v.is_object()) return "an object";
    if (v.is_boolean()) return "a boolean";
    if (v.is_null()) return "null";
    return v.type_name();
  }

  static std::string describe(const json& v) {
    if (v.is_array()) return "an array of " + std::to_string(v.size());
    return type_name(v);
  }

  const json& require(const json& j, const char* key) const {
    auto it = j.find(key);
    if (it == j.end()) fail("", std::string("missing key \"") + key + "\"");
    return *it;
  }

  double number(const json& v, const std::string& path) const {
    if (!v.is_number()) fail(path, "expected a number, found " + type_name(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(path, "not finite (" + format_decimal(d) + ")");
    return d;
  }

  void nested_values(const json& v, std::size_t level, const std::string& path,
                     const std::vector<TableAxis>& axes, std::vector<double>& out) const {
    if (level == d_) {
      out.push_back(number(v, path));
      return;
    }
    if (!v.is_array() || v.size() != sizes_[level])
      fail(path, "expected an array of " + std::to_string(sizes_[level]) + " (axis " +
                     squote(axes[level].name) + "), found " + describe(v));
    for (std::size_t i = 0; i < v.size(); ++i)
      nested_values(v[i], level + 1, path + "[" + std::to_string(i) + "]", axes, out);
  }

  const std::string& origin_;
  std::size_t d_ = 0;
  std::vector<std::size_t> sizes_;
};

bool is_json_path(const std::string& path) {
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  return ext == ".json";
}

/// One-line reason from a nlohmann parse error ("syntax error while parsing ...").
std::string parse_reason(const json::parse_error& e) { return json_reason(e.what()); }

}  // namespace

std::string json_reason(std::string what) {
  if (const auto tag = what.find("] "); what.rfind("[json.exception.", 0) == 0 && tag != std::string::npos)
    what = what.substr(tag + 2);
  // A parse error's position ("parse error at line 4, column 2: ") is given by the caller.
  if (const auto colon = what.find(": "); what.rfind("parse error", 0) == 0 && colon != std::string::npos)
    what = what.substr(colon + 2);
  for (char& c : what)
    if (c == '\n' || c == '\r') c = ' ';
  return what;
}

FunctionTable table_from_csv(const std::string& text, const std::string& origin) {
  return CsvParser(text, origin).parse();
}

FunctionTable table_from_json(const nlohmann::json& j, const std::string& origin) {
  return JsonParser(origin).parse(j);
}

FunctionTable load_table_file(const std::string& path) {
  return table_from_text(read_input_file(path, "table file", InputCaps::kTable), path);
}

FunctionTable table_from_text(const std::string& text, const std::string& path) {
  if (!is_json_path(path)) return table_from_csv(text, path);

  if (trim(text).empty()) throw InputError(path + ":1: empty file");
  json j;
  try {
    j = parse_strict_json(text, path);
  } catch (const json::out_of_range& e) {
    // A number too large for a double ("1e999") is reported so, not as a parse error.
    throw InputError(path + ": invalid JSON: " + json_reason(e.what()));
  } catch (const json::parse_error& e) {
    // e.byte counts the bytes read, the offending one included; at the end of the
    // input, report the line of the last non-blank character.
    std::size_t at = e.byte > 0 ? static_cast<std::size_t>(e.byte) - 1 : 0;
    if (at >= text.size()) at = text.find_last_not_of(" \t\r\n");
    const std::size_t line = 1 + static_cast<std::size_t>(std::count(
                                     text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
    throw InputError(path + ":" + std::to_string(line) + ": invalid JSON: " + parse_reason(e));
  }
  return table_from_json(j, path);
}

}  // namespace hybridsim
