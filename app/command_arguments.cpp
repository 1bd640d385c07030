#include "app/command_arguments.h"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "app/json_locations.h"

namespace facewarp {

using json = nlohmann::json;

Expected<CommandArguments> CommandArguments::parse(const Command& command) {
  if (line_nested_deeper(command.arguments))
    return Error{fmt::format("{}: the arguments nest more than {} levels deep", command.name, max_json_depth)};
  json object;
  try {
    object = json::parse(command.arguments.empty() ? "{}" : command.arguments);
  } catch (const json::exception& e) {
    return Error{fmt::format("{}: the arguments are not JSON: {}", command.name, e.what())};
  }
  if (!object.is_object()) return Error{command.name + ": the arguments must be a JSON object"};
  return CommandArguments(command.name, std::move(object));
}

void CommandArguments::fail(const std::string& what) const {
  throw CommandError{command_ + ": " + what};
}

void CommandArguments::check_keys(const std::string& spec) const {
  // The quoted words of the spec are the keys it knows (and a few values, which do no harm); those
  // followed by ':' are listed in the error.
  std::set<std::string> known, keys;
  std::string listed;
  for (size_t open = spec.find('"'); open != std::string::npos; open = spec.find('"', open + 1)) {
    size_t close = spec.find('"', open + 1);
    if (close == std::string::npos) break;
    std::string word = spec.substr(open + 1, close - open - 1);
    known.insert(word);
    if (close + 1 < spec.size() && spec[close + 1] == ':' && keys.insert(word).second)
      listed += (listed.empty() ? "" : ", ") + word;
    open = close;
  }
  for (const auto& item : object_.items())
    if (!known.count(item.key()))
      fail(fmt::format("unknown argument \"{}\" ({})", item.key(),
                       listed.empty() ? "it takes none" : "it takes " + listed));
}

const json& CommandArguments::raw(const char* key) const {
  if (!has(key)) fail(fmt::format("missing argument \"{}\"", key));
  return object_[key];
}

std::string CommandArguments::text(const char* key) const {
  const json& value = raw(key);
  if (!value.is_string() || value.get<std::string>().empty())
    fail(fmt::format("\"{}\" must be a non-empty string", key));
  return value.get<std::string>();
}

std::string CommandArguments::text_or(const char* key, const std::string& fallback) const {
  if (!has(key)) return fallback;
  const json& value = raw(key);
  if (!value.is_string()) fail(fmt::format("\"{}\" must be a string", key));
  return value.get<std::string>();
}

double CommandArguments::number(const char* key) const {
  const json& value = raw(key);
  if (!value.is_number() || !std::isfinite(value.get<double>())) fail(fmt::format("\"{}\" must be a number", key));
  return value.get<double>();
}

int CommandArguments::integer(const char* key) const {
  const json& value = raw(key);
  if (!value.is_number_integer()) fail(fmt::format("\"{}\" must be an integer", key));
  return value.get<int>();
}

bool CommandArguments::flag(const char* key) const {
  const json& value = raw(key);
  if (!value.is_boolean()) fail(fmt::format("\"{}\" must be true or false", key));
  return value.get<bool>();
}

namespace {

glm::dvec3 read_point(const CommandArguments& a, const json& value, const char* key) {
  if (!value.is_array() || value.size() != 3) a.fail(fmt::format("\"{}\" must be [x, y, z]", key));
  glm::dvec3 p;
  for (int k = 0; k < 3; ++k) {
    if (!value[k].is_number() || !std::isfinite(value[k].get<double>()))
      a.fail(fmt::format("\"{}\" must be three finite numbers", key));
    // A point of a scene is within a kilometre of its origin in any unit; beyond that it is a mistake.
    if (std::abs(value[k].get<double>()) > 1e9) a.fail(fmt::format("\"{}\" must lie within ±1e9 of the origin", key));
    p[k] = value[k].get<double>();
  }
  return p;
}

}  // namespace

CommandArguments CommandArguments::nested(const char* key) const {
  const json& value = raw(key);
  if (!value.is_object()) fail(fmt::format("\"{}\" must be a JSON object", key));
  return CommandArguments(command_, value);
}

glm::dvec3 CommandArguments::point(const char* key) const {
  return read_point(*this, raw(key), key);
}

std::vector<glm::dvec3> CommandArguments::points(const char* key) const {
  const json& value = raw(key);
  if (!value.is_array()) fail(fmt::format("\"{}\" must be an array of [x, y, z]", key));
  std::vector<glm::dvec3> result;
  for (const auto& item : value) result.push_back(read_point(*this, item, key));
  return result;
}

std::vector<std::string> CommandArguments::names(const char* key) const {
  const json& value = raw(key);
  if (!value.is_array()) fail(fmt::format("\"{}\" must be an array of names", key));
  std::vector<std::string> result;
  for (const auto& item : value) {
    if (!item.is_string()) fail(fmt::format("\"{}\" must be an array of names", key));
    result.push_back(item.get<std::string>());
  }
  return result;
}

std::vector<int> CommandArguments::integers(const char* key) const {
  const json& value = raw(key);
  if (!value.is_array()) fail(fmt::format("\"{}\" must be an array of integers", key));
  std::vector<int> result;
  for (const auto& item : value) {
    if (!item.is_number_integer()) fail(fmt::format("\"{}\" must be an array of integers", key));
    result.push_back(item.get<int>());
  }
  return result;
}

}  // namespace facewarp
