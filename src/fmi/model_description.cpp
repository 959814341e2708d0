// modelDescription.xml of FMI 2.0 and 3.0 (pugixml): the variables, the continuous states
// and their derivatives (ModelStructure), the Model Exchange interface and its flags.
#include <algorithm>
#include <charconv>
#include <map>
#include <sstream>

#include <pugixml.hpp>

#include "hybridsim/fmi/fmu_model.hpp"

namespace hybridsim::fmi {

namespace {

bool truthy(const pugi::xml_attribute& a) {
  const std::string v = a.as_string();
  return v == "true" || v == "1";
}

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> out;
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}

bool parse_unsigned(const char* s, unsigned long long& v) {
  const char* end = s + std::char_traits<char>::length(s);
  auto r = std::from_chars(s, end, v);
  return r.ec == std::errc() && r.ptr == end && r.ptr != s;
}

}  // namespace

std::size_t FmuVariable::size() const {
  std::size_t n = 1;
  for (std::size_t d : dims) n *= d;
  return n;
}

void FmuModel::read_description(const std::string& xml) {
  const std::string where = path_ + ": modelDescription.xml";
  pugi::xml_document doc;
  const pugi::xml_parse_result r = doc.load_buffer(xml.data(), xml.size());
  if (!r)
    throw FmuError(where + ": malformed XML (" + r.description() + " at byte " + std::to_string(r.offset) +
                   ")");
  const pugi::xml_node root = doc.child("fmiModelDescription");
  if (!root) throw FmuError(where + ": no <fmiModelDescription> element");
  version_text_ = root.attribute("fmiVersion").as_string();
  if (version_text_.rfind("2.", 0) == 0)
    version_ = FmiVersion::Fmi2;
  else if (version_text_.rfind("3.", 0) == 0)
    version_ = FmiVersion::Fmi3;
  else
    throw FmuError(where + ": fmiVersion '" + version_text_ + "' (hybridsim reads FMI 2.0 and 3.0)");
  const bool v3 = version_ == FmiVersion::Fmi3;
  model_name_ = root.attribute("modelName").as_string();
  token_ = root.attribute(v3 ? "instantiationToken" : "guid").as_string();
  if (model_name_.empty()) throw FmuError(where + ": no modelName");
  if (const pugi::xml_node me = root.child("ModelExchange")) {
    me_identifier_ = me.attribute("modelIdentifier").as_string();
    if (me_identifier_.empty()) throw FmuError(where + ": <ModelExchange> without modelIdentifier");
    directional_ =
        truthy(me.attribute(v3 ? "providesDirectionalDerivatives" : "providesDirectionalDerivative"));
    // FMI 2's default is true, FMI 3's false.
    const pugi::xml_attribute n = me.attribute("needsCompletedIntegratorStep");
    needs_completed_step_ = n ? truthy(n) : !v3;
  }
  co_simulation_ = static_cast<bool>(root.child("CoSimulation"));

  // Units of declared types (FMI 2 SimpleType/Real@unit; FMI 3 Float64Type@unit).
  std::map<std::string, std::string> type_units;
  for (const pugi::xml_node t : root.child("TypeDefinitions").children()) {
    const pugi::xml_node real = v3 ? t : t.child("Real");
    if (real && real.attribute("unit"))
      type_units[t.attribute("name").as_string()] = real.attribute("unit").as_string();
  }

  std::map<std::uint32_t, std::size_t> by_vr;  // FMI 3: derivative= and Dimension refer by vr
  std::vector<std::string> derivative_attr;
  const pugi::xml_node vars = root.child("ModelVariables");
  for (const pugi::xml_node node : vars.children()) {
    if (node.type() != pugi::node_element) continue;
    FmuVariable v;
    pugi::xml_node typed = node;
    if (!v3) {
      if (std::string(node.name()) != "ScalarVariable") continue;
      for (const pugi::xml_node c : node.children())
        if (c.type() == pugi::node_element && std::string(c.name()) != "Annotations") {
          typed = c;
          break;
        }
      if (typed == node)
        throw FmuError(where + ": ScalarVariable '" + node.attribute("name").as_string() +
                       "' has no type element");
    }
    v.type = typed.name();
    v.name = node.attribute("name").as_string();
    if (v.name.empty()) throw FmuError(where + ": a variable without a name");
    unsigned long long vr = 0;
    if (!parse_unsigned(node.attribute("valueReference").as_string(), vr) || vr > 0xffffffffULL)
      throw FmuError(where + ": variable '" + v.name + "' has no valid valueReference");
    v.vr = static_cast<std::uint32_t>(vr);
    v.causality = node.attribute("causality").as_string("local");
    const bool is_float = v.type == "Real" || v.type == "Float64" || v.type == "Float32";
    v.variability = node.attribute("variability").as_string(is_float ? "continuous" : "discrete");
    v.initial = node.attribute("initial").as_string();
    v.description = node.attribute("description").as_string();
    v.unit = typed.attribute("unit").as_string();
    if (v.unit.empty())
      if (auto it = type_units.find(typed.attribute("declaredType").as_string()); it != type_units.end())
        v.unit = it->second;
    if (const pugi::xml_attribute s = typed.attribute("start")) {
      if (v.type == "String")
        v.start = {s.as_string()};
      else
        v.start = split_words(s.as_string());
    }
    derivative_attr.push_back(typed.attribute("derivative").as_string());
    by_vr.emplace(v.vr, variables_.size());
    variables_.push_back(std::move(v));
  }
  auto by_name = [&](std::size_t i) { return "variable '" + variables_[i].name + "'"; };
  // Dimensions (FMI 3): a fixed size, or a structural parameter's start value.
  if (v3) {
    std::size_t i = 0;
    for (const pugi::xml_node node : vars.children()) {
      if (node.type() != pugi::node_element) continue;
      for (const pugi::xml_node d : node.children("Dimension")) {
        unsigned long long size = 0;
        if (d.attribute("start")) {
          if (!parse_unsigned(d.attribute("start").as_string(), size))
            throw FmuError(where + ": " + by_name(i) + ": Dimension start is not a size");
        } else {
          unsigned long long ref = 0;
          auto it = parse_unsigned(d.attribute("valueReference").as_string(), ref)
                        ? by_vr.find(static_cast<std::uint32_t>(ref))
                        : by_vr.end();
          if (it == by_vr.end() || variables_[it->second].start.size() != 1 ||
              !parse_unsigned(variables_[it->second].start[0].c_str(), size))
            throw FmuError(where + ": " + by_name(i) +
                           ": Dimension refers to no structural parameter with a start size");
        }
        variables_[i].dims.push_back(static_cast<std::size_t>(size));
      }
      ++i;
    }
  }
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (derivative_attr[i].empty()) continue;
    unsigned long long ref = 0;
    if (!parse_unsigned(derivative_attr[i].c_str(), ref))
      throw FmuError(where + ": " + by_name(i) + ": derivative='" + derivative_attr[i] +
                     "' is not a reference");
    if (v3) {
      auto it = by_vr.find(static_cast<std::uint32_t>(ref));
      if (it == by_vr.end()) throw FmuError(where + ": " + by_name(i) + ": derivative of no variable");
      variables_[i].derivative_of = static_cast<long>(it->second);
    } else {
      if (ref < 1 || ref > variables_.size())
        throw FmuError(where + ": " + by_name(i) + ": derivative index out of range");
      variables_[i].derivative_of = static_cast<long>(ref - 1);
    }
  }

  // The state vector: one entry per derivative listed in ModelStructure, in order.
  const pugi::xml_node ms = root.child("ModelStructure");
  auto add_derivative = [&](std::size_t d) {
    const FmuVariable& dv = variables_[d];
    if (dv.derivative_of < 0)
      throw FmuError(where + ": ModelStructure lists " + by_name(d) +
                     " as a derivative, but it names no state");
    const std::size_t s = static_cast<std::size_t>(dv.derivative_of);
    if (variables_[s].size() != dv.size())
      throw FmuError(where + ": " + by_name(d) + " and its state differ in size");
    for (std::size_t k = 0; k < dv.size(); ++k) {
      states_.push_back({s, k, element_name(s, k)});
      derivatives_.push_back({d, k, element_name(d, k)});
    }
  };
  if (v3) {
    for (const pugi::xml_node u : ms.children("ContinuousStateDerivative")) {
      unsigned long long ref = 0;
      auto it = parse_unsigned(u.attribute("valueReference").as_string(), ref)
                    ? by_vr.find(static_cast<std::uint32_t>(ref))
                    : by_vr.end();
      if (it == by_vr.end()) throw FmuError(where + ": ContinuousStateDerivative refers to no variable");
      add_derivative(it->second);
    }
    event_indicators_ = static_cast<std::size_t>(
        std::distance(ms.children("EventIndicator").begin(), ms.children("EventIndicator").end()));
  } else {
    for (const pugi::xml_node u : ms.child("Derivatives").children("Unknown")) {
      unsigned long long idx = 0;
      if (!parse_unsigned(u.attribute("index").as_string(), idx) || idx < 1 || idx > variables_.size())
        throw FmuError(where + ": Derivatives/Unknown index out of range");
      add_derivative(static_cast<std::size_t>(idx - 1));
    }
    unsigned long long n = 0;
    if (root.attribute("numberOfEventIndicators") &&
        !parse_unsigned(root.attribute("numberOfEventIndicators").as_string(), n))
      throw FmuError(where + ": numberOfEventIndicators is not a count");
    event_indicators_ = static_cast<std::size_t>(n);
  }
}

std::optional<std::size_t> FmuModel::find_variable(const std::string& name) const {
  for (std::size_t i = 0; i < variables_.size(); ++i)
    if (variables_[i].name == name) return i;
  return std::nullopt;
}

std::string FmuModel::element_name(std::size_t var, std::size_t offset) const {
  const FmuVariable& v = variables_[var];
  if (v.dims.empty()) return v.name;
  std::vector<std::size_t> idx(v.dims.size());
  for (std::size_t d = v.dims.size(); d-- > 0;) {
    idx[d] = offset % v.dims[d] + 1;
    offset /= v.dims[d];
  }
  std::string s = v.name + "[";
  for (std::size_t d = 0; d < idx.size(); ++d) {
    if (d) s += ',';
    s += std::to_string(idx[d]);
  }
  return s + "]";
}

FmuElement FmuModel::element(const std::string& name) const {
  if (auto i = find_variable(name)) {
    if (variables_[*i].size() != 1)
      throw FmuError("'" + name + "' is an array of " + std::to_string(variables_[*i].size()) +
                     " elements: name one, e.g. " + element_name(*i, 0));
    return {*i, 0, name};
  }
  // NAME[i] or NAME[i,j] of an FMI 3 array, 1-based.
  const auto open = name.find('[');
  if (open != std::string::npos && name.back() == ']') {
    if (auto i = find_variable(name.substr(0, open)); i && !variables_[*i].dims.empty()) {
      const FmuVariable& v = variables_[*i];
      std::vector<std::string> parts;
      std::string inner = name.substr(open + 1, name.size() - open - 2);
      std::replace(inner.begin(), inner.end(), ',', ' ');
      parts = split_words(inner);
      if (parts.size() != v.dims.size())
        throw FmuError("'" + name + "': " + v.name + " has " + std::to_string(v.dims.size()) +
                       " dimension(s)");
      std::size_t offset = 0;
      for (std::size_t d = 0; d < parts.size(); ++d) {
        unsigned long long k = 0;
        if (!parse_unsigned(parts[d].c_str(), k) || k < 1 || k > v.dims[d])
          throw FmuError("'" + name + "': index " + parts[d] + " is out of range 1.." +
                         std::to_string(v.dims[d]));
        offset = offset * v.dims[d] + static_cast<std::size_t>(k - 1);
      }
      return {*i, offset, name};
    }
  }
  std::string msg = "no variable '" + name + "' in the FMU";
  // The nearest name by a plain edit distance (the spec layer's helper is above this one).
  std::size_t best = std::string::npos;
  std::string near;
  for (const auto& v : variables_) {
    const std::string& b = v.name;
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t a = 1; a <= name.size(); ++a) {
      cur[0] = a;
      for (std::size_t j = 1; j <= b.size(); ++j)
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (name[a - 1] == b[j - 1] ? 0 : 1)});
      std::swap(prev, cur);
    }
    if (prev[b.size()] < best) best = prev[b.size()], near = b;
  }
  if (!near.empty() && best <= std::max<std::size_t>(2, name.size() / 3))
    msg += " (did you mean '" + near + "'?)";
  throw FmuError(msg);
}

}  // namespace hybridsim::fmi
