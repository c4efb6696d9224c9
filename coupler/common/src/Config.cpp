#include "armorflow/common/Config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "armorflow/common/Error.hpp"

namespace armorflow::config {
namespace {

std::vector<std::string> splitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : key) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

// Navigates without creating nodes (yaml-cpp's operator[] on a non-const node would insert).
// Note: yaml-cpp's Node::operator= assigns *into* the referenced node; rebinding uses reset().
YAML::Node lookup(const YAML::Node& root, const std::string& key) {
  YAML::Node cur;
  cur.reset(root);
  for (const auto& part : splitKey(key)) {
    if (!cur.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& constCur = cur;
    YAML::Node next = constCur[part];
    if (!next) return YAML::Node(YAML::NodeType::Undefined);
    cur.reset(next);
  }
  return cur;
}

std::string scalarText(const YAML::Node& n) {
  if (!n) return "<missing>";
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

bool toDouble(const YAML::Node& n, double& out) {
  if (!n.IsScalar()) return false;
  const std::string& s = n.Scalar();
  if (s.empty()) return false;
  try {
    std::size_t pos = 0;
    out = std::stod(s, &pos);
    while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos]))) ++pos;
    return pos == s.size() && std::isfinite(out);
  } catch (...) {
    return false;
  }
}

bool toLong(const YAML::Node& n, long& out) {
  double d = 0;
  if (!toDouble(n, d)) return false;
  if (std::floor(d) != d || std::fabs(d) > 9.0e15) return false;
  out = static_cast<long>(d);
  return true;
}

bool toBool(const YAML::Node& n, bool& out) {
  if (!n.IsScalar()) return false;
  std::string s = n.Scalar();
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  if (s == "true" || s == "yes" || s == "on") {
    out = true;
    return true;
  }
  if (s == "false" || s == "no" || s == "off") {
    out = false;
    return true;
  }
  return false;
}

std::string fmtNum(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

}  // namespace

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::optional<std::pair<std::string, std::string>> splitAssignment(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) return std::nullopt;
  return std::make_pair(text.substr(0, eq), text.substr(eq + 1));
}

// ---------------------------------------------------------------- Document
namespace {

constexpr std::size_t kMaxExtendsDepth = 16;

// Records `file` as the origin of `path` and of every key below it; `replace` false keeps the
// origins already recorded (those of a base's own base).
void recordOrigins(const YAML::Node& n, const std::string& path, const std::string& file,
                   bool replace, std::map<std::string, std::string>& origin) {
  if (!path.empty()) {
    if (replace)
      origin[path] = file;
    else
      origin.emplace(path, file);
  }
  if (!n.IsMap()) return;
  for (auto it = n.begin(); it != n.end(); ++it)
    if (it->first.IsScalar())
      recordOrigins(it->second, path.empty() ? it->first.Scalar() : path + "." + it->first.Scalar(),
                    file, replace, origin);
}

void forgetOriginsBelow(const std::string& path, std::map<std::string, std::string>& origin) {
  const std::string below = path + ".";
  for (auto it = origin.lower_bound(below); it != origin.end() && it->first.starts_with(below);)
    it = origin.erase(it);
}

// `over` laid over `base`: a new map whose key and value nodes are the two documents' own (so
// their marks, the lines where() reports, stay those of their files), in the base's order with
// the new keys after. Sections merge; any other value replaces the base's. The top-level
// "extends" of `over` is left out.
YAML::Node overlay(const YAML::Node& base, const YAML::Node& over, const std::string& path,
                   const std::string& overFile, std::map<std::string, std::string>& origin) {
  YAML::Node out(YAML::NodeType::Map);
  out.SetStyle(base.Style());  // a section written {a: 1, b: 2} stays so in dump()
  auto full = [&](const std::string& k) { return path.empty() ? k : path + "." + k; };
  auto take = [&](const YAML::Node& key, const YAML::Node& value) {
    forgetOriginsBelow(full(key.Scalar()), origin);
    recordOrigins(value, full(key.Scalar()), overFile, true, origin);
    out.force_insert(key, value);
  };
  for (auto it = base.begin(); it != base.end(); ++it) {
    YAML::Node mineKey, mine(YAML::NodeType::Undefined);
    if (it->first.IsScalar())
      for (auto o = over.begin(); o != over.end(); ++o)
        if (o->first.IsScalar() && o->first.Scalar() == it->first.Scalar()) {
          mineKey.reset(o->first);
          mine.reset(o->second);
          break;
        }
    if (!mine.IsDefined())
      out.force_insert(it->first, it->second);
    else if (mine.IsMap() && it->second.IsMap())
      out.force_insert(it->first,
                       overlay(it->second, mine, full(it->first.Scalar()), overFile, origin));
    else
      take(mineKey, mine);
  }
  for (auto it = over.begin(); it != over.end(); ++it) {
    if (!it->first.IsScalar()) {
      out.force_insert(it->first, it->second);  // refused by validation, with its line
      continue;
    }
    if (path.empty() && it->first.Scalar() == "extends") continue;
    if (!base[it->first.Scalar()].IsDefined()) take(it->first, it->second);  // const: no insert
  }
  return out;
}

}  // namespace

Document Document::load(const std::string& path, const std::vector<std::string>& overrides) {
  std::vector<std::string> chain;
  Document d = loadChain(path, chain);
  for (const auto& o : overrides) d.applyOverride(o);
  return d;
}

Document Document::loadChain(const std::string& path, std::vector<std::string>& chain) {
  std::ifstream in(path);
  if (!in) {
    if (chain.empty()) throw Error(ExitCode::Config, "config file '" + path + "' cannot be opened");
    throw Error(ExitCode::Config, "config file '" + path + "' (the base named by 'extends' in '" +
                                      chain.back() + "') cannot be opened");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  Document d = fromString(ss.str(), path);
  const YAML::Node ext = std::as_const(d.root_)["extends"];  // const: looks up, inserts nothing
  if (!ext.IsDefined()) return d;

  const std::string where = d.where("extends");
  if (!ext.IsScalar() || ext.Scalar().empty())
    throw Error(ExitCode::Config, where + ": key 'extends' is '" + scalarText(ext) +
                                      "': expected the path of a base config file, relative to "
                                      "this file (e.g. extends: flume-1to1.yaml)");
  namespace fs = std::filesystem;
  const fs::path basePath = (fs::path(path).parent_path() / ext.Scalar()).lexically_normal();
  // A file's identity for the cycle check: its canonical path (links resolved), or its absolute
  // lexical path where that cannot be had.
  auto identity = [](const fs::path& p) {
    std::error_code ec;
    fs::path c = fs::weakly_canonical(p, ec);
    if (ec || c.empty()) c = fs::absolute(p, ec).lexically_normal();
    return c;
  };
  const fs::path baseId = identity(basePath);
  chain.push_back(path);
  for (std::size_t i = 0; i < chain.size(); ++i) {
    if (identity(chain[i]) != baseId) continue;
    std::string loop;
    for (std::size_t j = i; j < chain.size(); ++j) loop += chain[j] + " -> ";
    throw Error(ExitCode::Config, where + ": key 'extends' is '" + ext.Scalar() +
                                      "', which makes a cycle: " + loop + basePath.string() +
                                      "; expected a base that does not lead back to this file");
  }
  if (chain.size() > kMaxExtendsDepth)
    throw Error(ExitCode::Config, where + ": key 'extends' is '" + ext.Scalar() + "': more than " +
                                      std::to_string(kMaxExtendsDepth) +
                                      " files extend one another; expected a shorter chain");
  std::error_code ec;
  if (!fs::is_regular_file(basePath, ec))
    throw Error(ExitCode::Config, where + ": key 'extends' is '" + ext.Scalar() + "', but '" +
                                      basePath.string() +
                                      "' is not a readable file: expected the path of a base "
                                      "config file, relative to this file");
  Document base = loadChain(basePath.string(), chain);
  chain.pop_back();

  Document out;
  out.file_ = path;
  out.origin_ = std::move(base.origin_);
  recordOrigins(base.root_, "", base.file_, false, out.origin_);
  out.root_ = overlay(base.root_, d.root_, "", path, out.origin_);
  return out;
}

Document Document::fromString(const std::string& text, const std::string& name,
                              const std::vector<std::string>& overrides) {
  Document d;
  d.file_ = name;
  try {
    d.root_ = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(ExitCode::Config, name + ":" + std::to_string(e.mark.line + 1) +
                                      ": not valid YAML: " + e.msg);
  }
  if (d.root_.IsNull()) d.root_ = YAML::Node(YAML::NodeType::Map);
  if (!d.root_.IsMap())
    throw Error(ExitCode::Config, name + ":1: the top level must be a map of sections (key: value)");
  for (const auto& o : overrides) d.applyOverride(o);
  return d;
}

void Document::applyOverride(const std::string& assignment) {
  const auto kv = splitAssignment(assignment);
  if (!kv)
    throw Error(ExitCode::Config, "--set '" + assignment + "': expected key=value (e.g. dem.contact.kn=1e8)");
  const auto& [key, text] = *kv;
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(ExitCode::Config, "--set " + assignment + ": value is not valid YAML: " + e.msg);
  }
  if (!value.IsDefined() || (value.IsNull() && text.empty())) value = YAML::Node(std::string());
  set(key, value);
  overridden_[key] = "--set " + assignment;
}

void Document::set(const std::string& key, const YAML::Node& value) {
  const auto parts = splitKey(key);
  YAML::Node node;
  node.reset(root_);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node child = node[parts[i]];
    if (!child.IsMap()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child.reset(node[parts[i]]);
    }
    node.reset(child);
  }
  node[parts.back()] = value;
}

YAML::Node Document::at(const std::string& key) const { return lookup(root_, key); }

std::string Document::where(const std::string& key) const {
  for (const auto& [k, text] : overridden_) {
    if (key == k || key.rfind(k + ".", 0) == 0) return text;
  }
  // The line of the deepest existing key along the path (the key itself, not its value, so a
  // section's line is where its name stands).
  int line = -1;
  std::string found;  // the deepest existing key along the path
  YAML::Node cur;
  cur.reset(root_);
  for (const auto& part : splitKey(key)) {
    if (!cur.IsMap()) break;
    bool hit = false;
    for (auto it = cur.begin(); it != cur.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == part) {
        if (it->first.Mark().line >= 0) line = it->first.Mark().line + 1;
        found += (found.empty() ? "" : ".") + part;
        YAML::Node next = it->second;
        cur.reset(next);
        hit = true;
        break;
      }
    }
    if (!hit) break;
  }
  const auto from = origin_.find(found);
  const std::string& file = from == origin_.end() ? file_ : from->second;
  return file + (line > 0 ? ":" + std::to_string(line) : "");
}

std::string Document::dump() const {
  YAML::Emitter e;
  e << root_;
  return std::string(e.c_str()) + "\n";
}

// ---------------------------------------------------------------- KeySpec
KeySpec& KeySpec::operator=(const KeySpec& o) {
  if (this == &o) return *this;
  key = o.key;
  type = o.type;
  unit = o.unit;
  doc = o.doc;
  required = o.required;
  def.reset(o.def);
  min = o.min;
  max = o.max;
  minCount = o.minCount;
  maxCount = o.maxCount;
  choices = o.choices;
  item = o.item;
  return *this;
}

std::string KeySpec::expected() const {
  switch (type) {
    case Type::Number:
      return "a number in [" + fmtNum(min) + ", " + fmtNum(max) + "]" +
             (unit.empty() ? "" : " (" + unit + ")");
    case Type::Integer:
      return "an integer in [" + fmtNum(min) + ", " + fmtNum(max) + "]";
    case Type::Boolean:
      return "true or false";
    case Type::String:
      return "a string";
    case Type::Choice:
      return "one of: " + joined(choices);
    case Type::Vector3:
      return "a list of 3 numbers, each in [" + fmtNum(min) + ", " + fmtNum(max) + "]" +
             (unit.empty() ? "" : " (" + unit + ")");
    case Type::NumberList:
      return "a list of " + std::to_string(minCount) + ".." + std::to_string(maxCount) +
             " numbers, each in [" + fmtNum(min) + ", " + fmtNum(max) + "]" +
             (unit.empty() ? "" : " (" + unit + ")");
    case Type::List:
      return "a list of " + std::to_string(minCount) + ".." + std::to_string(maxCount) + " items";
    case Type::Map:
      return "a map";
  }
  return "?";
}

// ---------------------------------------------------------------- Schema
Schema::Schema()
    : keys_(new std::vector<KeySpec>), removed_(new std::vector<std::pair<std::string, std::string>>) {}
Schema::~Schema() {
  delete keys_;
  delete removed_;
}
Schema::Schema(const Schema& o)
    : keys_(new std::vector<KeySpec>(*o.keys_)),
      removed_(new std::vector<std::pair<std::string, std::string>>(*o.removed_)) {}
Schema& Schema::operator=(const Schema& o) {
  if (this != &o) {
    *keys_ = *o.keys_;
    *removed_ = *o.removed_;
  }
  return *this;
}
Schema& Schema::remove(const std::string& key, const std::string& why) {
  const auto before = keys_->size();
  keys_->erase(std::remove_if(keys_->begin(), keys_->end(),
                              [&](const KeySpec& k) { return k.key == key; }),
               keys_->end());
  if (keys_->size() == before) throw std::logic_error("config key to remove is not declared: " + key);
  removed_->emplace_back(key, why);
  return *this;
}
const std::string* Schema::removedReason(const std::string& key) const {
  for (const auto& [k, why] : *removed_)
    if (key == k || key.rfind(k + ".", 0) == 0) return &why;
  return nullptr;
}
const std::vector<KeySpec>& Schema::keys() const { return *keys_; }
const KeySpec* Schema::find(const std::string& key) const {
  for (const auto& k : *keys_)
    if (k.key == key) return &k;
  return nullptr;
}

namespace {
KeySpec& add(std::vector<KeySpec>& keys, const std::string& key, Type t, const std::string& doc) {
  for (const auto& k : keys)
    if (k.key == key) throw std::logic_error("config key declared twice: " + key);
  keys.push_back(KeySpec{});
  KeySpec& s = keys.back();
  s.key = key;
  s.type = t;
  s.doc = doc;
  return s;
}
}  // namespace

Schema& Schema::number(const std::string& key, std::optional<double> def, double min, double max,
                       const std::string& unit, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::Number, doc);
  s.min = min;
  s.max = max;
  s.unit = unit;
  s.required = !def;
  if (def) s.def = YAML::Node(*def);
  return *this;
}
Schema& Schema::integer(const std::string& key, std::optional<long> def, long min, long max,
                        const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::Integer, doc);
  s.min = static_cast<double>(min);
  s.max = static_cast<double>(max);
  s.required = !def;
  if (def) s.def = YAML::Node(*def);
  return *this;
}
Schema& Schema::boolean(const std::string& key, std::optional<bool> def, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::Boolean, doc);
  s.required = !def;
  if (def) s.def = YAML::Node(*def);
  return *this;
}
Schema& Schema::string(const std::string& key, std::optional<std::string> def,
                       const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::String, doc);
  s.required = !def;
  if (def) s.def = YAML::Node(*def);
  return *this;
}
Schema& Schema::choice(const std::string& key, std::optional<std::string> def,
                       const std::vector<std::string>& choices, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::Choice, doc);
  s.choices = choices;
  s.required = !def;
  if (def) s.def = YAML::Node(*def);
  return *this;
}
Schema& Schema::vector3(const std::string& key, std::optional<std::array<double, 3>> def,
                        double min, double max, const std::string& unit, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::Vector3, doc);
  s.min = min;
  s.max = max;
  s.unit = unit;
  s.required = !def;
  if (def) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (double v : *def) n.push_back(v);
    s.def = n;
  }
  return *this;
}
Schema& Schema::numberList(const std::string& key, std::optional<std::vector<double>> def,
                           double min, double max, std::size_t minCount, std::size_t maxCount,
                           const std::string& unit, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::NumberList, doc);
  s.min = min;
  s.max = max;
  s.minCount = minCount;
  s.maxCount = maxCount;
  s.unit = unit;
  s.required = !def;
  if (def) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (double v : *def) n.push_back(v);
    s.def = n;
  }
  return *this;
}
Schema& Schema::list(const std::string& key, const Schema& item, std::size_t minCount,
                     std::size_t maxCount, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::List, doc);
  s.item = std::make_shared<Schema>(item);
  s.minCount = minCount;
  s.maxCount = maxCount;
  s.required = minCount > 0;
  if (!s.required) s.def = YAML::Node(YAML::NodeType::Sequence);
  return *this;
}
Schema& Schema::opaque(const std::string& key, const std::string& doc) {
  KeySpec& s = add(*keys_, key, Type::Map, doc);
  s.def = YAML::Node(YAML::NodeType::Map);
  return *this;
}
Schema& Schema::merge(const Schema& other, const std::string& prefix) {
  for (const auto& k : other.keys()) {
    KeySpec copy = k;
    copy.key = prefix.empty() ? k.key : prefix + "." + k.key;
    for (const auto& mine : *keys_)
      if (mine.key == copy.key) throw std::logic_error("config key declared twice: " + copy.key);
    keys_->push_back(copy);
  }
  for (const auto& [k, why] : *other.removed_)
    removed_->emplace_back(prefix.empty() ? k : prefix + "." + k, why);
  return *this;
}

namespace {
// A default as a person writes it: 0.2, not 0.20000000000000001.
std::string defaultText(const YAML::Node& n) {
  auto one = [](const YAML::Node& x) {
    double v = 0;
    if (x.IsScalar() && toDouble(x, v) && x.Scalar().find_first_of("0123456789") != std::string::npos) {
      std::ostringstream o;
      o << std::setprecision(10) << v;
      return o.str();
    }
    return scalarText(x);
  };
  if (n.IsSequence()) {
    std::string s = "[";
    for (std::size_t i = 0; i < n.size(); ++i) s += (i ? ", " : "") + one(n[i]);
    return s + "]";
  }
  return one(n);
}
}  // namespace

std::string Schema::reference(const std::string& title) const {
  std::ostringstream o;
  o << "## " << title << "\n\n| key | type / range | default | description |\n|---|---|---|---|\n";
  for (const auto& k : *keys_) {
    std::string def = k.required ? "required" : defaultText(k.def);
    o << "| `" << k.key << "` | " << k.expected() << " | " << def << " | " << k.doc << " |\n";
    if (k.type == Type::List && k.item) {
      for (const auto& f : k.item->keys()) {
        std::string d = f.required ? "required" : defaultText(f.def);
        o << "| `" << k.key << "[]." << f.key << "` | " << f.expected() << " | " << d << " | "
          << f.doc << " |\n";
      }
    }
  }
  return o.str();
}

// ---------------------------------------------------------------- validation
namespace {

using WhereOf = std::function<std::string(const std::string&)>;

void checkValue(const KeySpec& spec, const YAML::Node& n, const WhereOf& whereOf,
                const std::string& fullKey, std::vector<Issue>& issues);

// Every node of `node` that lookup() reaches, by its dotted path: one walk of the document
// instead of one from the root per declared key (a schema has some 450). As lookup(): only
// scalar keys, the first of duplicate keys, maps only; a key with a '.' is never reached.
void indexPaths(const YAML::Node& node, const std::string& path,
                std::unordered_map<std::string, YAML::Node>& index) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar()) continue;
    const std::string& k = it->first.Scalar();
    if (k.find('.') != std::string::npos) continue;
    std::string p = path.empty() ? k : path + "." + k;
    const bool isMap = it->second.IsMap();
    const auto [at, added] = index.emplace(std::move(p), it->second);
    if (added && isMap) indexPaths(it->second, at->first, index);
  }
}

void validateMap(const YAML::Node& node, const Schema& schema, const std::string& prefix,
                 const std::string& file, const WhereOf& whereOf, std::vector<Issue>& issues) {
  // Declared keys.
  std::unordered_map<std::string, YAML::Node> present;
  if (node.IsMap()) indexPaths(node, "", present);
  for (const auto& spec : schema.keys()) {
    const auto found = present.find(spec.key);
    if (found == present.end() || !found->second || found->second.IsNull()) {
      if (spec.required) {
        const std::string full = prefix + spec.key;
        const std::string where = whereOf(full);
        issues.push_back({where, full, "<missing>",
                          where + ": key '" + full + "' is required: expected " +
                              spec.expected() + " — " + spec.doc});
      }
      continue;
    }
    checkValue(spec, found->second, whereOf, prefix + spec.key, issues);
  }
  // Unknown keys: walk the document and compare with declared keys and their parents (views of
  // the schema's own strings, sorted and unique: the suggestions below go through them in this
  // order; sorted vectors rather than sets, one allocation each instead of one per key).
  std::vector<std::string_view> declared, parents;
  declared.reserve(schema.keys().size());
  for (const auto& spec : schema.keys()) {
    const std::string_view key = spec.key;
    declared.push_back(key);
    for (auto dot = key.find('.'); dot != std::string_view::npos; dot = key.find('.', dot + 1))
      parents.push_back(key.substr(0, dot));
  }
  for (auto* v : {&declared, &parents}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  auto contains = [](const std::vector<std::string_view>& v, std::string_view x) {
    return std::binary_search(v.begin(), v.end(), x);
  };
  std::function<void(const YAML::Node&, const std::string&)> walk = [&](const YAML::Node& n,
                                                                        const std::string& path) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      // For a key that is not a name: the file and the key's own line, and the section it is in
      // (ostringstream: GCC 12 -Wrestrict false positive on string concatenation).
      auto sectionName = [&] {
        std::string section = prefix + path;
        if (!section.empty() && section.back() == '.') section.pop_back();
        return section;
      };
      auto keyWhere = [&] {
        std::string where = whereOf(prefix + path);  // "file[:line]", or the --set that made it
        if (it->first.Mark().line >= 0 && where.rfind("--set", 0) != 0) {
          const auto colon = where.rfind(':');
          if (colon != std::string::npos &&
              where.find_first_not_of("0123456789", colon + 1) == std::string::npos)
            where.resize(colon);
          std::ostringstream w;
          w << where << ':' << it->first.Mark().line + 1;
          where = w.str();
        }
        return where;
      };
      auto inSection = [&] {
        const std::string section = sectionName();
        return section.empty() ? std::string("the top level") : "'" + section + "'";
      };
      if (!it->first.IsScalar()) {  // e.g. "{[1, 2]: x}" or "? {a: 1}": not a key name
        const std::string where = keyWhere(), section = sectionName();
        std::ostringstream msg;
        msg << where << ": a key in " << inSection() << " is '" << scalarText(it->first)
            << "': expected a plain key name";
        issues.push_back({where, section, scalarText(it->first), msg.str()});
        continue;
      }
      const std::string& k = it->first.Scalar();  // lives in the document's node
      if (k.find('.') != std::string::npos) {
        // "fluid.density: 1025" is one key named "fluid.density": the readers split names at
        // '.' and would never see it, so the value would be dropped without a word.
        const std::string where = keyWhere();
        const auto parts = splitKey(k);
        std::string nested = "...";
        for (auto part = parts.rbegin(); part != parts.rend(); ++part)
          nested = *part + ": " + (part == parts.rbegin() ? nested : "{" + nested + "}");
        std::ostringstream msg;
        msg << where << ": key '" << k << "' in " << inSection()
            << " has a '.' in its name and would never be read: write nested sections, "
            << nested << " (dotted names are for --set)";
        issues.push_back({where, prefix + (path.empty() ? k : path + "." + k),
                          scalarText(it->second), msg.str()});
        continue;
      }
      const std::string p = path.empty() ? k : path + "." + k;
      if (contains(declared, p)) continue;  // checked above (an opaque map: not looked into)
      if (contains(parents, p)) {
        if (it->second.IsMap()) {
          walk(it->second, p);
        } else {
          const std::string where = whereOf(prefix + p);
          issues.push_back({where, prefix + p, scalarText(it->second),
                            where + ": key '" + prefix + p +
                                "' must be a section (a map of keys), got '" +
                                scalarText(it->second) + "'"});
        }
        continue;
      }
      const std::string where = whereOf(prefix + p);
      if (const std::string* why = schema.removedReason(p)) {
        issues.push_back({where, prefix + p, scalarText(it->second),
                          where + ": key '" + prefix + p + "' is not accepted here: " + *why});
        continue;
      }
      // Suggest the closest declared key at this level: the first of the siblings (in sorted
      // order) at the least edit distance, if that is at most 3. A sibling whose length differs
      // by at least the best distance so far, or by more than 3, cannot change the answer.
      const std::string parent = path.empty() ? "" : path + ".";
      std::vector<std::string> siblings;
      std::string best;
      std::size_t bestD = 1000;
      for (auto d = std::lower_bound(declared.begin(), declared.end(), parent);
           d != declared.end() && d->starts_with(parent); ++d) {
        const auto dot = d->find('.', parent.size());
        const std::string_view rest =
            d->substr(parent.size(), dot == std::string_view::npos ? dot : dot - parent.size());
        if (std::find(siblings.begin(), siblings.end(), rest) != siblings.end()) continue;
        siblings.emplace_back(rest);
        const std::size_t lengthGap = rest.size() > k.size() ? rest.size() - k.size()
                                                             : k.size() - rest.size();
        if (lengthGap > 3 || lengthGap >= bestD) continue;
        const auto dist = editDistance(siblings.back(), k);
        if (dist < bestD) {
          bestD = dist;
          best = siblings.back();
        }
      }
      std::string msg = where + ": unknown key '" + prefix + p + "'";
      if (bestD <= 3) msg += " (did you mean '" + best + "'?)";
      msg += "; valid keys here: " + joined(siblings);
      issues.push_back({where, prefix + p, scalarText(it->second), msg});
    }
  };
  (void)file;
  if (node.IsMap()) walk(node, "");
}

void checkValue(const KeySpec& spec, const YAML::Node& n, const WhereOf& whereOf,
                const std::string& full, std::vector<Issue>& issues) {
  auto bad = [&](const std::string& why) {
    const std::string where = whereOf(full);
    issues.push_back({where, full, scalarText(n),
                      where + ": key '" + full + "' = '" + scalarText(n) + "': " + why +
                          "expected " + spec.expected()});
  };
  switch (spec.type) {
    case Type::Number: {
      double v = 0;
      if (!toDouble(n, v)) return bad("not a number; ");
      if (v < spec.min || v > spec.max) return bad("out of range; ");
      break;
    }
    case Type::Integer: {
      long v = 0;
      if (!toLong(n, v)) return bad("not an integer; ");
      if (static_cast<double>(v) < spec.min || static_cast<double>(v) > spec.max)
        return bad("out of range; ");
      break;
    }
    case Type::Boolean: {
      bool b = false;
      if (!toBool(n, b)) return bad("");
      break;
    }
    case Type::String:
      if (!n.IsScalar()) return bad("");
      break;
    case Type::Choice:
      if (!n.IsScalar() ||
          std::find(spec.choices.begin(), spec.choices.end(), n.Scalar()) == spec.choices.end())
        return bad("unknown choice; ");
      break;
    case Type::Vector3:
    case Type::NumberList: {
      if (!n.IsSequence()) return bad("");
      const std::size_t lo = spec.type == Type::Vector3 ? 3 : spec.minCount;
      const std::size_t hi = spec.type == Type::Vector3 ? 3 : spec.maxCount;
      if (n.size() < lo || n.size() > hi) return bad("wrong length; ");
      for (const auto& e : n) {
        double v = 0;
        if (!toDouble(e, v)) return bad("an element is not a number; ");
        if (v < spec.min || v > spec.max) return bad("an element is out of range; ");
      }
      break;
    }
    case Type::List: {
      if (!n.IsSequence()) return bad("");
      if (n.size() < spec.minCount || n.size() > spec.maxCount) return bad("wrong length; ");
      const std::string where = whereOf(full);
      std::size_t i = 0;
      for (const auto& item : n) {
        const std::string itemKey = full + "[" + std::to_string(i) + "]";
        const int line = item.Mark().line;
        const std::string file = where.substr(0, where.rfind(':') == std::string::npos
                                                     ? where.size()
                                                     : where.rfind(':'));
        const std::string itemWhere =
            line >= 0 && where.rfind("--set", 0) != 0 ? file + ":" + std::to_string(line + 1) : where;
        if (!item.IsMap()) {
          issues.push_back({itemWhere, itemKey, scalarText(item),
                            itemWhere + ": '" + itemKey + "' must be a map with keys: " +
                                [&] {
                                  std::vector<std::string> names;
                                  for (const auto& f : spec.item->keys()) names.push_back(f.key);
                                  return joined(names);
                                }()});
        } else {
          validateMap(item, *spec.item, itemKey + ".", file,
                      [&](const std::string&) { return itemWhere; }, issues);
        }
        ++i;
      }
      break;
    }
    case Type::Map:
      if (!n.IsMap()) return bad("");
      break;
  }
}

}  // namespace

std::vector<Issue> validate(const Document& doc, const Schema& schema) {
  std::vector<Issue> issues;
  validateMap(doc.root(), schema, "", doc.file(),
              [&](const std::string& key) { return doc.where(key); }, issues);
  return issues;
}

void validateOrThrow(const Document& doc, const Schema& schema) {
  const auto issues = validate(doc, schema);
  if (issues.empty()) return;
  std::string msg = "configuration '" + doc.file() + "' refused (" + std::to_string(issues.size()) +
                    (issues.size() == 1 ? " problem" : " problems") + "):";
  for (const auto& i : issues) msg += "\n  " + i.message;
  throw Error(ExitCode::Config, msg);
}

// ---------------------------------------------------------------- Config
YAML::Node Config::value(const std::string& key) const {
  const std::string full = prefix_ + key;
  YAML::Node n = doc_->at(full);
  if (n && !n.IsNull()) return n;
  const KeySpec* s = schema_->find(full);
  if (!s) s = schema_->find(key);
  if (!s) throw std::logic_error("config key not declared in the schema: " + full);
  if (s->required)
    throw Error(ExitCode::Config, doc_->where(full) + ": key '" + full + "' is required");
  return s->def;
}

YAML::Node Config::node(const std::string& key) const { return value(key); }

double Config::number(const std::string& key) const {
  double v = 0;
  if (!toDouble(value(key), v))
    throw Error(ExitCode::Config, where(key) + ": key '" + prefix_ + key + "' is not a number");
  return v;
}
long Config::integer(const std::string& key) const {
  long v = 0;
  if (!toLong(value(key), v))
    throw Error(ExitCode::Config, where(key) + ": key '" + prefix_ + key + "' is not an integer");
  return v;
}
bool Config::boolean(const std::string& key) const {
  bool v = false;
  if (!toBool(value(key), v))
    throw Error(ExitCode::Config, where(key) + ": key '" + prefix_ + key + "' is not true/false");
  return v;
}
std::string Config::string(const std::string& key) const { return value(key).as<std::string>(); }
std::array<double, 3> Config::vector3(const std::string& key) const {
  const auto v = numberList(key);
  if (v.size() != 3)
    throw Error(ExitCode::Config, where(key) + ": key '" + prefix_ + key + "' needs 3 numbers");
  return {v[0], v[1], v[2]};
}
std::vector<double> Config::numberList(const std::string& key) const {
  std::vector<double> out;
  for (const auto& e : value(key)) {
    double d = 0;
    if (!toDouble(e, d))
      throw Error(ExitCode::Config, where(key) + ": key '" + prefix_ + key + "' has a non-number");
    out.push_back(d);
  }
  return out;
}
bool Config::has(const std::string& key) const {
  const YAML::Node n = doc_->at(prefix_ + key);
  return n && !n.IsNull();
}
std::vector<YAML::Node> Config::listItems(const std::string& key) const {
  std::vector<YAML::Node> out;
  for (const auto& e : value(key)) out.push_back(e);
  return out;
}

double itemNumber(const YAML::Node& item, const std::string& field) {
  double v = 0;
  if (!toDouble(item[field], v))
    throw Error(ExitCode::Config, "list item field '" + field + "' = '" + scalarText(item[field]) +
                                      "' is not a number");
  return v;
}
std::string itemString(const YAML::Node& item, const std::string& field) {
  if (!item[field] || !item[field].IsScalar())
    throw Error(ExitCode::Config, "list item field '" + field + "' is missing or not a string");
  return item[field].Scalar();
}
std::array<double, 3> itemVector3(const YAML::Node& item, const std::string& field) {
  const YAML::Node n = item[field];
  if (!n || !n.IsSequence() || n.size() != 3)
    throw Error(ExitCode::Config, "list item field '" + field + "' must be 3 numbers");
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!toDouble(n[i], out[i]))
      throw Error(ExitCode::Config, "list item field '" + field + "' has a non-number");
  }
  return out;
}
std::vector<double> itemNumberList(const YAML::Node& item, const std::string& field) {
  const YAML::Node n = item[field];
  if (!n || !n.IsSequence())
    throw Error(ExitCode::Config, "list item field '" + field + "' must be a list of numbers");
  std::vector<double> out(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!toDouble(n[i], out[i]))
      throw Error(ExitCode::Config, "list item field '" + field + "' = '" + scalarText(n) +
                                        "' has a non-number");
  }
  return out;
}

}  // namespace armorflow::config
