#include "gpu/shader.h"

#include <epoxy/gl.h>

#include <regex>
#include <sstream>

#include <fmt/format.h>
#include <glm/gtc/type_ptr.hpp>

#include "gpu/shader_sources.h"

namespace facewarp {
namespace {

const ShaderSource* find_source(const std::string& name) {
  for (const auto& source : shader_sources())
    if (source.name == name) return &source;
  return nullptr;
}

GLenum stage_of(const std::string& name) {
  if (name.ends_with(".vert")) return GL_VERTEX_SHADER;
  if (name.ends_with(".frag")) return GL_FRAGMENT_SHADER;
  if (name.ends_with(".comp")) return GL_COMPUTE_SHADER;
  return 0;
}

std::string info_log(GLuint object, bool program) {
  GLint length = 0;
  if (program)
    glGetProgramiv(object, GL_INFO_LOG_LENGTH, &length);
  else
    glGetShaderiv(object, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<size_t>(std::max(length, 1)), '\0');
  if (program)
    glGetProgramInfoLog(object, length, nullptr, log.data());
  else
    glGetShaderInfoLog(object, length, nullptr, log.data());
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
  return log;
}

}  // namespace

Expected<std::string> expanded_shader_source(const std::string& name) {
  const ShaderSource* source = find_source(name);
  if (!source) return Error{"no shader named '" + name + "' in gpu/shaders"};
  // Included text is framed by #line directives so that compiler messages keep the including file's
  // line numbers (GLSL's #line takes a number, so included lines count from 10000).
  static const std::regex include_line(R"(^\s*#include\s+"([^"]+)\"\s*$)");
  std::istringstream lines{std::string(source->text)};
  std::string line, text;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    std::smatch match;
    if (std::regex_match(line, match, include_line)) {
      auto included = expanded_shader_source(match[1]);
      if (!included) return Error{fmt::format("{}:{}: {}", name, number, included.error().message)};
      text += "#line 10001\n" + *included + fmt::format("\n#line {}\n", number + 1);
    } else {
      text += line + "\n";
    }
  }
  return text;
}

Expected<ShaderProgram> ShaderProgram::build(const std::vector<std::string>& stages,
                                             const std::vector<std::string>& feedback) {
  ShaderProgram result;
  result.program_ = glCreateProgram();
  std::vector<GLuint> shaders;
  auto cleanup = [&] {
    for (GLuint shader : shaders) glDeleteShader(shader);
  };
  for (const auto& name : stages) {
    auto text = expanded_shader_source(name);
    if (!text) {
      cleanup();
      return text.error();
    }
    GLuint shader = glCreateShader(stage_of(name));
    shaders.push_back(shader);
    const char* pointer = text->c_str();
    glShaderSource(shader, 1, &pointer, nullptr);
    glCompileShader(shader);
    GLint compiled = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &compiled);
    if (!compiled) {
      std::string log = info_log(shader, false);
      cleanup();
      return Error{fmt::format("gpu/shaders/{} does not compile (line numbers from 10001 are in an included file):\n{}",
                               name, log)};
    }
    glAttachShader(result.program_, shader);
  }
  if (!feedback.empty()) {
    std::vector<const char*> names;
    for (const auto& varying : feedback) names.push_back(varying.c_str());
    glTransformFeedbackVaryings(result.program_, static_cast<GLsizei>(names.size()), names.data(),
                                GL_INTERLEAVED_ATTRIBS);
  }
  glLinkProgram(result.program_);
  cleanup();
  GLint linked = 0;
  glGetProgramiv(result.program_, GL_LINK_STATUS, &linked);
  if (!linked) {
    std::string joined;
    for (const auto& name : stages) joined += (joined.empty() ? "" : " + ") + name;
    return Error{fmt::format("shaders {} do not link:\n{}", joined, info_log(result.program_, true))};
  }
  return result;
}

ShaderProgram::ShaderProgram(ShaderProgram&& other) noexcept : program_(other.program_) {
  other.program_ = 0;
}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& other) noexcept {
  std::swap(program_, other.program_);
  return *this;
}

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

void ShaderProgram::use() const {
  glUseProgram(program_);
}

void ShaderProgram::set(const char* name, int value) const {
  glUniform1i(glGetUniformLocation(program_, name), value);
}
void ShaderProgram::set(const char* name, float value) const {
  glUniform1f(glGetUniformLocation(program_, name), value);
}
void ShaderProgram::set(const char* name, const glm::vec3& value) const {
  glUniform3fv(glGetUniformLocation(program_, name), 1, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::ivec3& value) const {
  glUniform3iv(glGetUniformLocation(program_, name), 1, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::vec4& value) const {
  glUniform4fv(glGetUniformLocation(program_, name), 1, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::mat3& value) const {
  glUniformMatrix3fv(glGetUniformLocation(program_, name), 1, GL_FALSE, glm::value_ptr(value));
}
void ShaderProgram::set(const char* name, const glm::mat4& value) const {
  glUniformMatrix4fv(glGetUniformLocation(program_, name), 1, GL_FALSE, glm::value_ptr(value));
}

}  // namespace facewarp
