#include "armorflow/analysis/ParameterSpace.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "armorflow/common/Error.hpp"
#include "armorflow/coupling/RunSettings.hpp"

namespace armorflow::analysis {
namespace {

struct KeyPath {
  std::string listKey;    // "flow.steps" (or the whole key when not indexed)
  long index = -1;        // -1: not indexed
  std::string itemField;  // "velocity"
};

KeyPath splitIndexed(const std::string& key) {
  KeyPath p;
  const auto open = key.find('[');
  if (open == std::string::npos) {
    p.listKey = key;
    return p;
  }
  const auto close = key.find(']', open);
  if (close == std::string::npos || close + 1 >= key.size() || key[close + 1] != '.')
    throw configError("config key '" + key + "': expected LIST[INDEX].FIELD, e.g. flow.steps[1].velocity");
  p.listKey = key.substr(0, open);
  const std::string idx = key.substr(open + 1, close - open - 1);
  long v = -1;
  const auto r = std::from_chars(idx.data(), idx.data() + idx.size(), v);
  if (r.ec != std::errc() || r.ptr != idx.data() + idx.size() || v < 0)
    throw configError("config key '" + key + "': index '" + idx + "' is not an integer >= 0");
  p.index = v;
  p.itemField = key.substr(close + 2);
  if (p.itemField.find('[') != std::string::npos)
    throw configError("config key '" + key + "': only one list index is supported");
  return p;
}

config::Schema schemaFor(const config::Document& doc) {
  const YAML::Node solver = doc.at("services.cfd.solver");
  return coupling::runSchema(solver && solver.IsScalar() ? solver.Scalar() : "armorflow");
}

// The spec of a (possibly indexed) key. Error(Config) if unknown.
config::KeySpec specOf(const config::Schema& schema, const std::string& key) {
  const KeyPath p = splitIndexed(key);
  const config::KeySpec* s = schema.find(p.listKey);
  if (p.index >= 0) {
    if (!s || s->type != config::Type::List || !s->item)
      throw configError("unknown config key '" + key + "': '" + p.listKey + "' is not a list of items");
    const config::KeySpec* f = s->item->find(p.itemField);
    if (!f) {
      std::string fields;
      for (const auto& k : s->item->keys()) fields += (fields.empty() ? "" : ", ") + k.key;
      throw configError("unknown config key '" + key + "': items of '" + p.listKey +
                        "' have the fields " + fields);
    }
    return *f;
  }
  if (!s) {
    std::string best;
    std::size_t bestD = 1000;
    for (const auto& k : schema.keys()) {
      const std::size_t d = config::editDistance(key, k.key);
      if (d < bestD) {
        bestD = d;
        best = k.key;
      }
    }
    throw configError("unknown config key '" + key + "'" +
                      (bestD <= 4 ? " (did you mean '" + best + "'?)" : std::string()) +
                      "; `armorflow schema` lists every key");
  }
  return *s;
}

std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// "[min, max] unit" (an ostringstream: GCC 12 warns falsely on chained std::string +).
std::string rangeText(const config::KeySpec& spec) {
  std::ostringstream o;
  o << "[" << spec.min << ", " << spec.max << "]";
  if (!spec.unit.empty() && spec.unit != "-" && spec.unit != "1") o << " " << spec.unit;
  return o.str();
}

YAML::Node lookup(const YAML::Node& root, const std::string& dotted) {
  YAML::Node cur;
  cur.reset(root);
  std::istringstream in(dotted);
  std::string part;
  while (std::getline(in, part, '.')) {
    if (!cur.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& c = cur;
    YAML::Node next = c[part];
    if (!next) return YAML::Node(YAML::NodeType::Undefined);
    cur.reset(next);
  }
  return cur;
}

}  // namespace

std::string exactText(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

Parameter parseParameter(const std::string& text) {
  const auto kv = config::splitAssignment(text);
  const auto colon = kv ? kv->second.find(':') : std::string::npos;
  if (!kv || colon == std::string::npos)
    throw Error(ExitCode::Usage, "--key '" + text + "': expected KEY=LOWER:UPPER, e.g. dem.contact.stone.mu=0.3:0.9");
  Parameter p;
  p.key = kv->first;
  const std::string lo = kv->second.substr(0, colon), hi = kv->second.substr(colon + 1);
  auto parse = [&](const std::string& s, const char* which) {
    double v = 0;
    std::size_t used = 0;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || !std::isfinite(v))
      throw Error(ExitCode::Usage, "--key '" + text + "': " + which + " bound '" + s + "' is not a number");
    return v;
  };
  p.lower = parse(lo, "lower");
  p.upper = parse(hi, "upper");
  return p;
}

double valueOf(const config::Document& doc, const std::string& key) {
  const config::Schema schema = schemaFor(doc);
  const config::KeySpec spec = specOf(schema, key);
  const KeyPath p = splitIndexed(key);
  YAML::Node n;
  if (p.index >= 0) {
    const YAML::Node list = lookup(doc.root(), p.listKey);
    if (!list || !list.IsSequence() || static_cast<std::size_t>(p.index) >= list.size())
      throw configError("config key '" + key + "': " + doc.file() + " has " +
                        std::to_string(list && list.IsSequence() ? list.size() : 0) + " items in '" +
                        p.listKey + "'");
    const YAML::Node item = list[static_cast<std::size_t>(p.index)];
    n.reset(lookup(item, p.itemField));
  } else {
    n.reset(doc.at(key));
  }
  if (!n) n.reset(spec.def);
  if (!n || !n.IsScalar())
    throw configError("config key '" + key + "' has no value in " + doc.file() + " and no default");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw configError("config key '" + key + "': value '" + n.Scalar() + "' in " + doc.file() +
                      " is not a number");
  }
}

void checkParameter(Parameter& p, const config::Document& doc) {
  const config::Schema schema = schemaFor(doc);
  const config::KeySpec spec = specOf(schema, p.key);
  if (spec.type != config::Type::Number)
    throw configError("config key '" + p.key + "' is " + spec.expected() +
                      "; only number keys can be fitted");
  p.schemaMin = spec.min;
  p.schemaMax = spec.max;
  p.unit = spec.unit;
  const std::string range = rangeText(spec);
  if (!(p.lower < p.upper))
    throw configError("--key " + p.key + "=" + num(p.lower) + ":" + num(p.upper) +
                      ": lower bound must be below the upper bound");
  if (p.lower < spec.min || p.upper > spec.max)
    throw configError("--key " + p.key + "=" + num(p.lower) + ":" + num(p.upper) + ": bound " +
                      num(p.lower < spec.min ? p.lower : p.upper) + " is outside the schema range " +
                      range + " of " + p.key);
  p.start = valueOf(doc, p.key);
  if (p.start < p.lower || p.start > p.upper)
    throw configError("--key " + p.key + "=" + num(p.lower) + ":" + num(p.upper) +
                      ": the start value " + num(p.start) + " (from " + doc.file() +
                      ") is outside the bounds; set it inside with --set " + p.key + "=VALUE");
}

Parameter checkValue(const std::string& key, double value, const config::Document& doc) {
  const config::Schema schema = schemaFor(doc);
  const config::KeySpec spec = specOf(schema, key);
  if (spec.type != config::Type::Number)
    throw configError("config key '" + key + "' is " + spec.expected() + "; only number keys can be set");
  if (!std::isfinite(value) || value < spec.min || value > spec.max)
    throw configError("config key '" + key + "': value " + num(value) + " is outside the schema range " +
                      rangeText(spec));
  (void)valueOf(doc, key);  // the list item must exist
  Parameter p;
  p.key = key;
  p.lower = p.upper = p.start = value;
  p.schemaMin = spec.min;
  p.schemaMax = spec.max;
  p.unit = spec.unit;
  return p;
}

config::Document withValues(const config::Document& base, const std::vector<std::string>& keys,
                            const std::vector<double>& values) {
  config::Document d = config::Document::fromString(base.dump(), base.file());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const KeyPath p = splitIndexed(keys[i]);
    const YAML::Node value(exactText(values[i]));
    if (p.index < 0) {
      d.set(keys[i], value);
      continue;
    }
    YAML::Node list = YAML::Clone(lookup(d.root(), p.listKey));
    if (!list.IsSequence() || static_cast<std::size_t>(p.index) >= list.size())
      throw configError("config key '" + keys[i] + "': no item " + std::to_string(p.index) + " in '" +
                        p.listKey + "'");
    YAML::Node item = list[static_cast<std::size_t>(p.index)];
    // Nested field ("a.b") inside the item.
    std::istringstream in(p.itemField);
    std::string part;
    std::vector<std::string> parts;
    while (std::getline(in, part, '.')) parts.push_back(part);
    YAML::Node cur;
    cur.reset(item);
    for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
      YAML::Node next = cur[parts[k]];
      cur.reset(next);
    }
    cur[parts.back()] = value;
    d.set(p.listKey, list);
  }
  return d;
}

}  // namespace armorflow::analysis
