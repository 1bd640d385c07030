// Helpers of the scene-file tests: the error a scene text fails with, a one-place text edit, and the
// default scene re-homed in a test folder.
#pragma once

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "app/scene.h"
#include "test_support.h"

namespace facewarp::test {

// The message of the error `text` fails to parse with (as file "scene.json"); expects a failure.
inline std::string error_of(const std::string& text) {
  auto scene = parse_scene(text, "scene.json");
  EXPECT_FALSE(scene.ok());
  return scene.ok() ? "" : scene.error().message;
}

// `text` with its first `from` replaced by `to`; expects `from` to be there.
inline std::string replace(std::string text, const std::string& from, const std::string& to) {
  auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

// The default scene as if saved in `dir` (its mesh still the project's).
inline Scene default_scene_in(const std::filesystem::path& dir) {
  auto scene = load_scene(source_dir() / "scenes/default.json");
  EXPECT_TRUE(scene.ok());
  Scene copy = *scene;
  copy.path = dir / "scene.json";
  copy.mesh = (source_dir() / "scenes/default_head.obj").string();
  return copy;
}

// scenes/ict_neutral.json without its example shapes, written as `dir`/ict_neutral.json (its paths made
// absolute): for judging the deformer or a wrinkle model on the expressions that are its examples.
inline std::filesystem::path ict_scene_without_examples(const std::filesystem::path& dir) {
  auto scene = load_scene(source_dir() / "scenes/ict_neutral.json");
  EXPECT_TRUE(scene.ok());
  Scene copy = *scene;
  copy.mesh = std::filesystem::absolute(scene->resolve(scene->mesh)).lexically_normal().string();
  copy.examples = {};
  copy.deformer.examples = false;
  copy.path = dir / "ict_neutral.json";
  EXPECT_TRUE(save_scene(copy, copy.path).ok());
  return copy.path;
}

}  // namespace facewarp::test
