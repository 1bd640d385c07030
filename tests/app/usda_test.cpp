// The baked USD layer read back with a USD text parser (tests/app/usda_reader.h): its stage metadata
// follows the bake's axes, units and take, its Mesh holds the input's polygons and face-varying UVs, and
// every time sample holds the deformer's positions. The parser itself rejects malformed layers.
#include <algorithm>
#include <cmath>
#include <memory>

#include <glm/geometric.hpp>

#include <gtest/gtest.h>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "app/scene_bake.h"
#include "app/scene_deformer.h"
#include "app/usda_reader.h"
#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::largest_difference;

using usda::Value;

std::vector<glm::dvec3> points_of(const Value& value) {
  std::vector<glm::dvec3> out;
  EXPECT_EQ(value.kind, Value::Kind::array);
  for (const auto& item : value.items) {
    EXPECT_EQ(item.kind, Value::Kind::tuple);
    EXPECT_EQ(item.items.size(), 3u);
    if (item.items.size() == 3) out.emplace_back(item.items[0].number, item.items[1].number, item.items[2].number);
  }
  return out;
}

std::vector<int> integers_of(const Value& value) {
  std::vector<int> out;
  EXPECT_EQ(value.kind, Value::Kind::array);
  for (const auto& item : value.items) {
    EXPECT_TRUE(item.is_number());
    EXPECT_EQ(item.number, std::floor(item.number));
    out.push_back(static_cast<int>(item.number));
  }
  return out;
}

// Bakes frames 40:45 of the default take through the scene's deformer in `up` and `units` (empty: the
// scene's) and checks the layer against the options, the mesh and the deformer.
void check_baked_layer(const std::string& up, const std::string& units, const std::string& up_axis,
                       double meters_per_unit) {
  SCOPED_TRACE("--up '" + up + "' --units '" + units + "'");
  auto pipeline = run_pipeline(test::source_dir() / "scenes/default.json", Stage::binding);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  auto animation = load_scene_animation(pipeline->scene);
  ASSERT_TRUE(animation.ok()) << animation.error().message;
  auto deformer = make_scene_deformer(*pipeline);
  ASSERT_TRUE(deformer.ok()) << deformer.error().message;
  MeshDeformer& mesh_deformer = **deformer;
  const Mesh& mesh = pipeline->mesh;
  auto frame = export_frame(pipeline->scene, up, units);
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  auto range = parse_frame_range("40:45", *animation);
  ASSERT_TRUE(range.ok());
  BakeOptions options;
  options.format = BakeFormat::usda;
  options.range = *range;
  options.frame = *frame;
  FrameDeform deform = [&](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    mesh_deformer.deform(markers);
    return mesh_deformer.positions();
  };
  auto dir = test::temporary_dir();
  ASSERT_TRUE(bake(mesh, *animation, deform, dir, options).ok());
  auto text = read_file(dir / "take.usda");
  ASSERT_TRUE(text.ok());
  auto layer = usda::parse_usda(*text, "take.usda");
  ASSERT_TRUE(layer.ok()) << layer.error().message;

  // Stage metadata: axes, units, the baked frames and the take's rate.
  const int first = animation->take.first_frame + range->first, last = animation->take.first_frame + range->last;
  auto& metadata = layer->metadata;
  EXPECT_EQ(layer->version, "1.0");
  ASSERT_TRUE(metadata.contains("upAxis") && metadata.contains("metersPerUnit"));
  EXPECT_EQ(metadata["upAxis"].kind, Value::Kind::string);
  EXPECT_EQ(metadata["upAxis"].text, up_axis);
  EXPECT_DOUBLE_EQ(metadata["metersPerUnit"].number, meters_per_unit);
  EXPECT_EQ(metadata["startTimeCode"].number, first);
  EXPECT_EQ(metadata["endTimeCode"].number, last);
  EXPECT_EQ(metadata["timeCodesPerSecond"].number, animation->take.rate);
  EXPECT_EQ(metadata["framesPerSecond"].number, animation->take.rate);
  ASSERT_TRUE(metadata.contains("defaultPrim"));
  EXPECT_NE(layer->prim("/" + metadata["defaultPrim"].text), nullptr) << "defaultPrim names no prim";

  // The one Mesh: the input's polygons, corner for corner, and its UVs per corner.
  const usda::Prim* face = layer->prim("/" + metadata["defaultPrim"].text);
  ASSERT_NE(face, nullptr);
  const usda::Prim* usd_mesh = nullptr;
  for (const auto& child : face->children)
    if (child.type == "Mesh") usd_mesh = &child;
  ASSERT_NE(usd_mesh, nullptr);
  EXPECT_EQ(usd_mesh->specifier, "def");
  const auto faces = face_corners(mesh);
  std::vector<int> counts, indices;
  std::vector<glm::dvec2> uvs;
  for (const auto& polygon : faces) {
    counts.push_back(static_cast<int>(polygon.size()));
    for (int c : polygon) {
      indices.push_back(mesh.triangles[static_cast<size_t>(c) / 3][static_cast<size_t>(c) % 3]);
      uvs.push_back(mesh.corner_uvs[static_cast<size_t>(c)]);
    }
  }
  const auto* vertex_counts = usd_mesh->attribute("faceVertexCounts");
  const auto* vertex_indices = usd_mesh->attribute("faceVertexIndices");
  ASSERT_TRUE(vertex_counts && vertex_counts->value && vertex_indices && vertex_indices->value);
  EXPECT_EQ(vertex_counts->type, "int");
  EXPECT_TRUE(vertex_counts->array);
  EXPECT_EQ(integers_of(*vertex_counts->value), counts);
  EXPECT_EQ(integers_of(*vertex_indices->value), indices);
  EXPECT_GT(counts.size(), 0u);
  ASSERT_TRUE(mesh.has_uvs());
  const auto* st = usd_mesh->attribute("primvars:st");
  ASSERT_TRUE(st && st->value);
  EXPECT_EQ(st->type, "texCoord2f");
  ASSERT_TRUE(st->metadata.contains("interpolation"));
  EXPECT_EQ(st->metadata.at("interpolation").text, "faceVarying");
  ASSERT_EQ(st->value->items.size(), uvs.size()) << "one UV per face corner";
  double uv_error = 0.0;
  for (size_t i = 0; i < uvs.size(); ++i)
    uv_error = std::max(uv_error, glm::distance(glm::dvec2(st->value->items[i].items.at(0).number,
                                                           st->value->items[i].items.at(1).number),
                                                uvs[i]));
  EXPECT_LT(uv_error, 1e-6);

  // The head's materials (face, mouth socket, teeth) as GeomSubsets of its faces, in the materialBind family.
  ASSERT_EQ(group_names(mesh), (std::vector<std::string>{"face", "mouth_socket", "upper_teeth", "lower_teeth"}));
  const auto* family = usd_mesh->attribute("subsetFamily:materialBind:familyType");
  ASSERT_TRUE(family && family->value);
  EXPECT_EQ(family->value->text, "nonOverlapping");
  size_t in_subsets = 0;
  for (const FaceGroup& group : mesh.face_groups) {
    SCOPED_TRACE(group.name);
    const usda::Prim* subset = usd_mesh->child(group.name);
    ASSERT_NE(subset, nullptr);
    EXPECT_EQ(subset->type, "GeomSubset");
    EXPECT_EQ(subset->attribute("elementType")->value->text, "face");
    EXPECT_EQ(subset->attribute("familyName")->value->text, "materialBind");
    std::vector<int> expected;
    for (size_t f = 0; f < faces.size(); ++f)
      if (std::binary_search(group.polygons.begin(), group.polygons.end(),
                             mesh.triangle_polygon[static_cast<size_t>(faces[f][0]) / 3]))
        expected.push_back(static_cast<int>(f));
    EXPECT_EQ(integers_of(*subset->attribute("indices")->value), expected);
    in_subsets += expected.size();
  }
  EXPECT_EQ(in_subsets, faces.size());  // every face in one

  // Points: the rest pose as the default value, each baked frame as a time sample keyed by its number.
  std::vector<glm::dvec3> rest(mesh.positions.size());
  for (size_t v = 0; v < rest.size(); ++v) rest[v] = frame->apply(mesh.positions[v]);
  glm::dvec3 low(INFINITY), high(-INFINITY);
  for (const auto& p : rest) low = glm::min(low, p), high = glm::max(high, p);
  const double tolerance = 1e-5 * glm::distance(low, high);  // float precision of the head's size
  const auto* points = usd_mesh->attribute("points");
  ASSERT_TRUE(points && points->value);
  EXPECT_EQ(points->type, "point3f");
  EXPECT_LE(largest_difference(points_of(*points->value), rest), tolerance);
  ASSERT_EQ(points->time_samples.size(), static_cast<size_t>(last - first + 1));
  double worst = 0.0;
  for (int f = range->first; f <= range->last; ++f) {
    const auto& [time, sample] = points->time_samples[static_cast<size_t>(f - range->first)];
    EXPECT_EQ(time, animation->take.first_frame + f);
    mesh_deformer.deform(animation->take.frames[static_cast<size_t>(f)]);
    std::vector<glm::dvec3> expected = mesh_deformer.positions();
    for (auto& p : expected) p = frame->apply(p);
    double difference = largest_difference(points_of(sample), expected);
    EXPECT_LE(difference, tolerance) << "time " << time;
    worst = std::max(worst, difference);
  }
  std::printf("USD %s-up, %g m per unit: largest point difference %.3g (tolerance %.3g)\n", up_axis.c_str(),
              meters_per_unit, worst, tolerance);
}

TEST(Usda, BakedLayerInTheScenesConvention) {
  check_baked_layer("", "", "Y", 0.01);
}

TEST(Usda, BakedLayerZUpInMetres) {
  check_baked_layer("z", "m", "Z", 1.0);
}

TEST(Usda, ReaderReadsTheGrammar) {
  auto layer = usda::parse_usda(R"(#usda 1.0
(
    """A layer
over two lines"""
    customLayerData = {
        string creator = "hand"
        dictionary nested = { int[] list = [1, 2] }
    }
    subLayers = [@./base.usda@]
)

# a comment
def Xform "World" (
    prepend apiSchemas = ["GeomModelAPI"]
    kind = "assembly"
)
{
    custom uniform token[] names = ["a", "b"]
    double3 xformOp:translate = (1, -2.5e-3, .5)
    prepend rel material:binding = </World/Look> (
        "bound by hand"
    )
    reorder nameChildren = ["Look", "Child"]
    float weight.timeSamples = {
        1: 0.5,
        2.5: -inf,
    }
    over "Child" {
        matrix4d m = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
    }
    class "Look" {}
}
)",
                                "good.usda");
  ASSERT_TRUE(layer.ok()) << layer.error().message;
  EXPECT_EQ(layer->metadata.at("doc").text, "A layer\nover two lines");
  EXPECT_EQ(layer->metadata.at("customLayerData").entries.size(), 2u);
  EXPECT_EQ(layer->metadata.at("subLayers").items.at(0).kind, Value::Kind::asset);
  const auto* world = layer->prim("/World");
  ASSERT_NE(world, nullptr);
  EXPECT_EQ(world->type, "Xform");
  EXPECT_EQ(world->metadata.at("apiSchemas").items.size(), 1u);
  const auto* names = world->attribute("names");
  ASSERT_TRUE(names);
  EXPECT_TRUE(names->custom && names->uniform && names->array);
  EXPECT_DOUBLE_EQ(world->attribute("xformOp:translate")->value->items.at(1).number, -2.5e-3);
  EXPECT_EQ(world->attribute("material:binding")->value->kind, Value::Kind::path);
  EXPECT_EQ(world->attribute("material:binding")->metadata.at("comment").text, "bound by hand");
  const auto* weight = world->attribute("weight");
  ASSERT_EQ(weight->time_samples.size(), 2u);
  EXPECT_EQ(weight->time_samples[1].first, 2.5);
  EXPECT_TRUE(std::isinf(weight->time_samples[1].second.number));
  ASSERT_NE(layer->prim("/World/Child"), nullptr);
  EXPECT_EQ(layer->prim("/World/Child")->specifier, "over");
  EXPECT_EQ(layer->prim("/World/Look")->specifier, "class");
  EXPECT_EQ(layer->prim("/World/Nothing"), nullptr);
}

// Broken layers fail, naming the line at fault.
TEST(Usda, ReaderRejectsMalformedLayers) {
  const std::pair<const char*, const char*> broken[] = {
      {"#sdf 1.0\n", "take.usda:1:"},
      {"#usda 2.0\n", "take.usda:1:"},
      {"#usda 1.0\n(\n    upAxis = \"Y\n)\n", "take.usda:3:"},                                   // unterminated string
      {"#usda 1.0\n(\n    upAxis \"Y\"\n)\n", "take.usda:3:"},                                   // no '='
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    point3f[] points = [(1, 2, 3)\n}\n", "take.usda:5:"},  // array unclosed
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    int[] counts = [3, 3]\n", "take.usda:2:"},             // prim unclosed
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    vec3 p = (1, 2, 3)\n}\n", "take.usda:4:"},             // no such type
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    point3f[] = [(1, 2, 3)]\n}\n", "take.usda:4:"},        // no name
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    float a.timeSamples = {\n        1 [1]\n    }\n}\n", "take.usda:5:"},
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    float a.timeSamples = {\n        2: 1,\n        1: 2,\n    }\n}\n",
       "take.usda:6:"},                                                            // times out of order
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    float a = 1.2.3\n}\n", "take.usda:4:"},  // malformed number
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    float a = 1\n    float a = 2\n}\n", "take.usda:5:"},
      {"#usda 1.0\ndefine Mesh \"m\"\n{\n}\n", "take.usda:2:"},
      {"#usda 1.0\ndef Mesh \"a/b\"\n{\n}\n", "take.usda:2:"},
      {"#usda 1.0\ndef Mesh \"m\"\n{\n    float a = 1 $\n}\n", "take.usda:4:"},
  };
  for (const auto& [text, where] : broken) {
    auto layer = usda::parse_usda(text, "take.usda");
    ASSERT_FALSE(layer.ok()) << text;
    EXPECT_TRUE(layer.error().message.starts_with(where)) << layer.error().message << "\n" << text;
  }

  // A baked layer cut short is not a layer.
  auto dir = test::temporary_dir();
  Mesh triangle;
  triangle.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  triangle.triangles = {{0, 1, 2}};
  triangle.triangle_polygon = {0};
  triangle.polygon_count = 1;
  SceneAnimation animation;
  animation.take.rate = 24.0;
  animation.take.first_frame = 1;
  animation.take.frames.assign(3, std::vector<glm::dvec3>{{0, 0, 0}});
  animation.take.names = {"m"};
  std::vector<glm::dvec3> moved;
  FrameDeform lift = [&](std::span<const glm::dvec3> markers) -> const std::vector<glm::dvec3>& {
    moved = triangle.positions;
    for (auto& p : moved) p += markers[0];
    return moved;
  };
  BakeOptions options;
  options.format = BakeFormat::usda;
  options.frame.units = "cm";
  ASSERT_TRUE(bake(triangle, animation, lift, dir, options).ok());
  auto text = read_file(dir / "take.usda");
  ASSERT_TRUE(text.ok());
  auto whole = usda::parse_usda(*text, "take.usda");
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  EXPECT_EQ(whole->prim("/Face/mesh")->attribute("points")->time_samples.size(), 3u);
  EXPECT_FALSE(usda::parse_usda(text->substr(0, text->size() - 12), "take.usda").ok());
}

}  // namespace
}  // namespace facewarp
