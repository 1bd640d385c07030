// A reader of USD's text format (.usda) for checking what a bake writes: the `#usda 1.0` header, layer
// metadata, def/over/class prims with their metadata and children, attributes with default values and
// time samples, relationships; values are numbers, strings, asset paths, paths, tokens, tuples, arrays and
// dictionaries. Anything malformed is rejected with the line it is on. Composition (references, variants)
// is not evaluated; a layer is read as written.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "geometry/expected.h"

namespace facewarp::usda {

struct Value {
  enum class Kind { number, string, asset, path, token, tuple, array, dictionary };
  Kind kind = Kind::token;
  double number = 0.0;
  std::string text;                                    // string, asset, path or token
  std::vector<Value> items;                            // tuple or array
  std::vector<std::pair<std::string, Value>> entries;  // dictionary, in file order

  bool is_number() const { return kind == Kind::number; }
};

struct Attribute {
  std::string type;  // the value type's name ("point3f", "token"), or "rel" for a relationship
  bool array = false, uniform = false, custom = false;
  std::string name;  // with its namespaces ("primvars:st")
  std::optional<Value> value;
  std::vector<std::pair<double, Value>> time_samples;  // in file order
  std::map<std::string, Value> metadata;
  int line = 0;
};

struct Prim {
  std::string specifier;  // "def", "over" or "class"
  std::string type;       // empty when untyped
  std::string name;
  std::map<std::string, Value> metadata;
  std::vector<Attribute> attributes;
  std::vector<Prim> children;
  int line = 0;

  // The attribute of that name (default value and time samples merged), or null.
  const Attribute* attribute(std::string_view attribute_name) const;
  const Prim* child(std::string_view child_name) const;
};

struct Layer {
  std::string version;  // "1.0"
  std::map<std::string, Value> metadata;
  std::vector<Prim> prims;

  // The prim at an absolute path ("/Face/mesh"), or null.
  const Prim* prim(std::string_view path) const;
};

// Parses a layer; `name` names the text in errors ("take.usda:12: ...").
Expected<Layer> parse_usda(std::string_view text, const std::string& name);

}  // namespace facewarp::usda
