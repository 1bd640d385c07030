// GLSL programs built from the embedded sources of gpu/shaders: `#include "file"` lines are replaced by
// that file's text; compile and link errors name the shader file and line.
#pragma once

#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "geometry/expected.h"

namespace facewarp {

class ShaderProgram {
 public:
  // `stages`: source file names (".vert", ".frag"); `feedback`: vertex outputs captured by transform
  // feedback, interleaved, in this order.
  static Expected<ShaderProgram> build(const std::vector<std::string>& stages,
                                       const std::vector<std::string>& feedback = {});
  ShaderProgram() = default;
  ShaderProgram(ShaderProgram&& other) noexcept;
  ShaderProgram& operator=(ShaderProgram&& other) noexcept;
  ~ShaderProgram();

  unsigned id() const { return program_; }
  void use() const;
  // Setters for the bound program; names the program does not use are ignored.
  void set(const char* name, int value) const;
  void set(const char* name, float value) const;
  void set(const char* name, const glm::vec3& value) const;
  void set(const char* name, const glm::ivec3& value) const;
  void set(const char* name, const glm::vec4& value) const;
  void set(const char* name, const glm::mat3& value) const;
  void set(const char* name, const glm::mat4& value) const;

 private:
  unsigned program_ = 0;
};

// A shader file's text with its includes expanded; an error names a missing file.
Expected<std::string> expanded_shader_source(const std::string& name);

}  // namespace facewarp
