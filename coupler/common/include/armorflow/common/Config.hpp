#pragma once
// Configuration: a YAML document (yaml-cpp) plus --set overrides, validated against a Schema
// before anything starts. Keys are dotted paths ("dem.contact.kn"). Every declared key has a
// type, a default, a range or choices, a unit (SI) and a one-line description; unknown keys are
// refused with the list of valid ones. Errors name file, line, key, value and what was expected.
#include <yaml-cpp/yaml.h>

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace armorflow::config {

// A loaded configuration document. Overrides "key=value" are applied on load; value is parsed as
// YAML (so "x=1.5", "x=[1,2,3]" and "x={a: 1}" all work).
//
// A file may start from another: "extends: base.yaml" (a path relative to the file) loads the base
// first and lays this file's keys over it. Sections merge key by key; any other value, a list
// included, replaces the base's whole. The base may extend another in turn (at most 16 deep, no
// cycle). The resolved document has no "extends" key, and where() names the file each key came
// from.
class Document {
 public:
  static Document load(const std::string& path, const std::vector<std::string>& overrides = {});
  static Document fromString(const std::string& text, const std::string& name = "<string>",
                             const std::vector<std::string>& overrides = {});

  const std::string& file() const { return file_; }
  const YAML::Node& root() const { return root_; }
  // The node at a dotted key, or an undefined node.
  YAML::Node at(const std::string& key) const;
  // "file:line" of a key (or "--set key=value" if it came from an override).
  std::string where(const std::string& key) const;
  // The document as YAML text (the resolved config written into the run directory).
  std::string dump() const;
  // Sets a key programmatically (used by calibration / diagnosis to derive configs).
  void set(const std::string& key, const YAML::Node& value);

 private:
  static Document loadChain(const std::string& path, std::vector<std::string>& chain);
  void applyOverride(const std::string& assignment);
  std::string file_;
  YAML::Node root_;
  std::map<std::string, std::string> overridden_;  // key -> original "--set" text
  // With "extends": dotted key -> the file it came from (every key, sections included); empty
  // for a single file, whose keys all come from file_.
  std::map<std::string, std::string> origin_;
};

enum class Type { Number, Integer, Boolean, String, Choice, Vector3, NumberList, List, Map };

struct KeySpec;

// A schema: the declared keys of a document (or of each item of a list).
class Schema {
 public:
  Schema();
  ~Schema();
  Schema(const Schema&);
  Schema& operator=(const Schema&);

  Schema& number(const std::string& key, std::optional<double> def, double min, double max,
                 const std::string& unit, const std::string& doc);
  Schema& integer(const std::string& key, std::optional<long> def, long min, long max,
                  const std::string& doc);
  Schema& boolean(const std::string& key, std::optional<bool> def, const std::string& doc);
  Schema& string(const std::string& key, std::optional<std::string> def, const std::string& doc);
  Schema& choice(const std::string& key, std::optional<std::string> def,
                 const std::vector<std::string>& choices, const std::string& doc);
  Schema& vector3(const std::string& key, std::optional<std::array<double, 3>> def, double min,
                  double max, const std::string& unit, const std::string& doc);
  Schema& numberList(const std::string& key, std::optional<std::vector<double>> def, double min,
                     double max, std::size_t minCount, std::size_t maxCount,
                     const std::string& unit, const std::string& doc);
  // A list of maps, each validated against `item`.
  Schema& list(const std::string& key, const Schema& item, std::size_t minCount,
               std::size_t maxCount, const std::string& doc);
  // A free-form map that is passed on unvalidated (e.g. the section of an external solver).
  Schema& opaque(const std::string& key, const std::string& doc);
  // Adds all keys of another schema under a prefix ("" for none; the "." is added here:
  // merge(s, "dem") gives "dem.<key>"; read them back with Config(doc, schema, "dem.")).
  Schema& merge(const Schema& other, const std::string& prefix = "");
  // Removes a key; the document may then not contain it. `why` replaces the "unknown key" text
  // (e.g. "set it once at the top level: 'gravity'").
  Schema& remove(const std::string& key, const std::string& why);
  const std::string* removedReason(const std::string& key) const;

  const std::vector<KeySpec>& keys() const;
  const KeySpec* find(const std::string& key) const;

  // Markdown table of every key (docs/configuration.md is generated from it).
  std::string reference(const std::string& title) const;

 private:
  std::vector<KeySpec>* keys_;
  std::vector<std::pair<std::string, std::string>>* removed_;
};

struct KeySpec {
  KeySpec() = default;
  KeySpec(const KeySpec&) = default;
  // yaml-cpp's Node::operator= writes into the referenced node instead of rebinding, which would
  // corrupt a shared default when a vector of KeySpec is reshuffled; rebind with reset().
  KeySpec& operator=(const KeySpec& o);
  std::string key;
  Type type = Type::Number;
  std::string unit;
  std::string doc;
  bool required = false;  // no default
  YAML::Node def;         // the default (undefined when required)
  double min = 0, max = 0;
  std::size_t minCount = 0, maxCount = 0;
  std::vector<std::string> choices;
  std::shared_ptr<Schema> item;  // for Type::List
  std::string expected() const;  // "a number in [a, b] (unit)", "one of: x, y"
};

// One problem found by validation.
struct Issue {
  std::string where;  // file:line
  std::string key;
  std::string value;
  std::string message;  // full text
};

// Validates the whole document: every problem, not just the first.
std::vector<Issue> validate(const Document& doc, const Schema& schema);
// Throws armorflow::Error(ExitCode::Config) listing every issue, if there are any.
void validateOrThrow(const Document& doc, const Schema& schema);

// Typed, validated access with defaults from the schema.
class Config {
 public:
  Config(const Document& doc, const Schema& schema) : doc_(&doc), schema_(&schema) {}
  Config(const Document& doc, const Schema& schema, std::string prefix)
      : doc_(&doc), schema_(&schema), prefix_(std::move(prefix)) {}

  double number(const std::string& key) const;
  long integer(const std::string& key) const;
  bool boolean(const std::string& key) const;
  std::string string(const std::string& key) const;  // also for choices
  std::array<double, 3> vector3(const std::string& key) const;
  std::vector<double> numberList(const std::string& key) const;
  bool has(const std::string& key) const;  // given in the document (not defaulted)
  // Items of a list key, each as a Config over its own node.
  std::vector<YAML::Node> listItems(const std::string& key) const;
  YAML::Node node(const std::string& key) const;  // raw node, with the default if absent
  const Document& document() const { return *doc_; }
  const Schema& schema() const { return *schema_; }
  std::string where(const std::string& key) const { return doc_->where(prefix_ + key); }

 private:
  YAML::Node value(const std::string& key) const;
  const Document* doc_;
  const Schema* schema_;
  std::string prefix_;
};

// Reads a list item's field with a type check; used for items of Schema::list.
double itemNumber(const YAML::Node& item, const std::string& field);
std::string itemString(const YAML::Node& item, const std::string& field);
std::array<double, 3> itemVector3(const YAML::Node& item, const std::string& field);
// A list of numbers of any length (the caller checks the count), each read as validation reads
// a number (a value that passed validation reads back; yaml-cpp's as<double>() would refuse some).
std::vector<double> itemNumberList(const YAML::Node& item, const std::string& field);

// "KEY=VALUE" split at the first '=', the form of --set and of the analysis's --key KEY=LO:HI;
// nullopt when there is no '=' or the key is empty.
std::optional<std::pair<std::string, std::string>> splitAssignment(const std::string& text);

// Levenshtein edit distance, for the "did you mean" hints of unknown keys.
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace armorflow::config
