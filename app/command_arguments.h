// The arguments of a command (a scene command, a session action or a studio action) as one JSON
// object with typed accessors. An accessor that finds a missing or mistyped argument throws a
// CommandError naming the command and the argument; run_with_arguments turns it into an Error. One
// parser for every command, so that every command reports bad arguments the same way.
#pragma once

#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "geometry/expected.h"

namespace facewarp {

struct CommandError {
  std::string message;
};

class CommandArguments {
 public:
  // The command's arguments; an error when they are not a JSON object.
  static Expected<CommandArguments> parse(const Command& command);

  [[noreturn]] void fail(const std::string& what) const;
  // Fails on a key that `spec` (the command's documented arguments, e.g. {"name": string, "to":
  // string}) does not name: a misspelt argument is an error, not silently left out.
  void check_keys(const std::string& spec) const;
  const std::string& command() const { return command_; }
  bool has(const char* key) const { return object_.contains(key) && !object_[key].is_null(); }
  const nlohmann::json& raw(const char* key) const;
  std::string text(const char* key) const;  // a non-empty string
  // A string that may be empty, or `fallback` when absent.
  std::string text_or(const char* key, const std::string& fallback) const;
  double number(const char* key) const;  // finite
  double number_or(const char* key, double fallback) const { return has(key) ? number(key) : fallback; }
  int integer(const char* key) const;
  bool flag(const char* key) const;
  bool flag_or(const char* key, bool fallback) const { return has(key) ? flag(key) : fallback; }
  glm::dvec3 point(const char* key) const;  // [x, y, z], finite
  std::vector<glm::dvec3> points(const char* key) const;
  std::vector<std::string> names(const char* key) const;
  std::vector<int> integers(const char* key) const;
  // An object-valued argument, read with the same accessors.
  CommandArguments nested(const char* key) const;
  const nlohmann::json& object() const { return object_; }

 private:
  CommandArguments(std::string command, nlohmann::json object)
      : command_(std::move(command)), object_(std::move(object)) {}
  std::string command_;
  nlohmann::json object_;
};

// Parses the command's arguments and runs `body` on them; a CommandError becomes the result's error.
template <class Body>
auto run_with_arguments(const Command& command, Body&& body)
    -> decltype(body(std::declval<const CommandArguments&>())) {
  auto arguments = CommandArguments::parse(command);
  if (!arguments) return arguments.error();
  try {
    return body(*arguments);
  } catch (const CommandError& e) {
    return Error{e.message};
  }
}

}  // namespace facewarp
