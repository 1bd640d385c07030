// Scene files: the documented keys parse, save/load round-trips (with unknown keys kept), and every
// kind of bad input names the file, the line and the offending key or marker.
#include "app/scene.h"

#include <fstream>

#include <gtest/gtest.h>

#include "geometry/file_io.h"
#include "scene_test_support.h"
#include "test_support.h"

namespace facewarp {
namespace {

using test::error_of;
using test::replace;

const char* example = R"({ "format": "facewarp-scene", "version": 1, "units": "cm",
  "mesh": "head.obj",
  "markers": [ {"name": "chin", "vertex": 1234}, {"name": "brow_L", "position": [3.1, 8.0, 9.2]},
               {"name": "lip0", "vertex": 1}, {"name": "lip1", "vertex": 2}, {"name": "lip2", "vertex": 3},
               {"name": "lip3", "vertex": 4}, {"name": "brow_R", "vertex": 5} ],
  "boundaries": [ {"name": "mouth", "kind": "mouth", "markers": ["lip0", "lip1", "lip2", "lip3"]},
                  {"name": "mask",  "kind": "mask",  "markers": ["chin", "brow_L", "brow_R"]} ],
  "mirror": {"enabled": false, "pairs": [["brow_L", "brow_R"]]},
  "projection": {"type": "cylindrical"},
  "topology": {"mode": "conforming"} }
)";

TEST(Scene, DocumentedExampleParses) {
  auto scene = parse_scene(example, "/data/shots/scene.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->units, "cm");
  EXPECT_EQ(scene->resolve(scene->mesh), std::filesystem::path("/data/shots/head.obj"));
  ASSERT_EQ(scene->markers.size(), 7u);
  EXPECT_EQ(scene->markers[0].vertex, 1234);
  ASSERT_TRUE(scene->markers[1].position.has_value());
  EXPECT_EQ(*scene->markers[1].position, glm::dvec3(3.1, 8.0, 9.2));
  EXPECT_EQ(scene->boundaries[0].kind, BoundaryKind::mouth);
  EXPECT_EQ(scene->boundaries[1].markers, (std::vector<std::string>{"chin", "brow_L", "brow_R"}));
  EXPECT_FALSE(scene->mirror);
  ASSERT_EQ(scene->mirror_pairs.size(), 1u);
  EXPECT_EQ(scene->projection, ProjectionChoice::cylindrical);
  EXPECT_EQ(scene->topology_mode, TopologyMode::conforming);
}

// A mesh at no standard scale: its unit a multiple of one, read and written as given; anything else is
// refused where it stands.
TEST(Scene, UnitsMayBeAMultipleOfOne) {
  auto scene = parse_scene(replace(example, R"("units": "cm")", R"("units": "0.29 cm")"), "s.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->units, "0.29 cm");
  auto again = parse_scene(scene_json(*scene), "s.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->units, "0.29 cm");
  auto bad = parse_scene(replace(example, R"("units": "cm")", R"("units": "0.29 furlong")"), "s.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("s.json:1"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("units '0.29 furlong' must be one of mm, cm, m, in, or a multiple of one"),
            std::string::npos)
      << bad.error().message;
}

TEST(Scene, DefaultsForOptionalKeys) {
  auto scene = parse_scene(R"({"format": "facewarp-scene", "version": 1, "mesh": "m.obj"})", "s.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->projection, ProjectionChoice::automatic);
  EXPECT_EQ(scene->topology_mode, TopologyMode::conforming);
  EXPECT_TRUE(scene->markers.empty());
}

TEST(Scene, SaveLoadRoundTripKeepsUnknownKeys) {
  std::string text = replace(example, R"("units": "cm",)", R"("units": "cm", "lighting": {"exposure": 40},)");
  auto scene = parse_scene(text, "in.json");
  ASSERT_TRUE(scene.ok());
  auto warnings = scene_warnings(text, "in.json");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "in.json:1: unknown key 'lighting' is kept but not used by this version");
  auto path = test::temporary_dir() / "out.json";
  ASSERT_TRUE(save_scene(*scene, path).ok());
  auto again = load_scene(path);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(scene_json(*again), scene_json(*scene));
  EXPECT_NE(read_file(path)->find(R"("lighting": {"exposure":40})"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp-" + std::to_string(::getpid())));
}

TEST(Scene, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of(replace(example, R"("vertex": 1234)", R"("vertex": "1234")")),
            "scene.json:3: expected an integer, found string (markers/0/vertex)");
  EXPECT_EQ(error_of(replace(example, R"({"name": "lip3", "vertex": 4})", R"({"name": "lip2", "vertex": 4})")),
            "scene.json:5: duplicate marker name 'lip2' (also marker 4) (markers/5/name)");
  EXPECT_EQ(error_of(replace(example, R"("markers": ["lip0", "lip1", "lip2", "lip3"])",
                             R"("markers": ["lip0", "lip1", "lipX", "lip3"])")),
            "scene.json:6: boundary 'mouth' names unknown marker 'lipX' (boundaries/0/markers/2)");
  EXPECT_EQ(
      error_of(replace(example, R"("markers": ["chin", "brow_L", "brow_R"])", R"("markers": ["chin", "brow_L"])")),
      "scene.json:7: boundary 'mask' has 2 markers; a loop needs at least 3 (boundaries/1/markers)");
  EXPECT_NE(error_of(replace(example, R"("kind": "mouth")", R"("kind": "nose")")).find("unknown value 'nose'"),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("type": "cylindrical")", R"("type": "conic")"))
                .find("scene.json:9: unknown value 'conic'"),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"({"name": "chin", "vertex": 1234})", R"({"name": "chin"})"))
                .find("marker 'chin' needs exactly one of \"vertex\" or \"position\""),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"([3.1, 8.0, 9.2])", R"([3.1, 8.0])")).find("three numbers"), std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("vertex": 1234)", R"("vertex": -3)")).find("negative"), std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("version": 1)", R"("version": 7)")).find("newer"), std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("facewarp-scene")", R"("other")")).find("format must be"), std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("enabled": false)", R"("enabled": "no")")).find("expected true or false"),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"(["brow_L", "brow_R"])", R"(["brow_L", "brow_L"])")).find("more than one"),
            std::string::npos);
  // A marker twice in a boundary, an unknown key in one, an edge offset where the surface folds.
  EXPECT_NE(error_of(replace(example, R"(["lip0", "lip1", "lip2", "lip3"])", R"(["lip0", "lip1", "lip2", "lip1"])"))
                .find("boundary 'mouth' names marker 'lip1' more than once"),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("kind": "mouth",)", R"("kind": "mouth", "closed": true,)"))
                .find("boundary 'mouth': unknown key 'closed'"),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("topology": {"mode": "conforming"} })",
                             R"("topology": {"mode": "conforming"},
  "edge_offsets": [{"from": "lip0", "to": "lip1", "along": 1e30, "across": 0}] })"))
                .find("is beyond ±0.5 of the edge's length"),
            std::string::npos);
  EXPECT_NE(error_of(replace(example, R"("mesh": "head.obj",)", "")).find("missing required key 'mesh'"),
            std::string::npos);
  EXPECT_EQ(error_of("{\n  \"format\": \"facewarp-scene\",\n  \"version\": 1,,\n}"),
            "scene.json:3:16: invalid JSON: syntax error while parsing object key - unexpected ','; expected string "
            "literal");
  EXPECT_NE(error_of("[1, 2]").find("expected an object"), std::string::npos);
  EXPECT_EQ(error_of("{\n  \"format\": \"facewarp-scene\",\n  \"version\": 1e400\n}"),
            "scene.json:3: invalid JSON: number overflow parsing '1e400'");
}

TEST(Scene, CameraTexturesAndWrinklesRoundTrip) {
  std::string text = replace(example, R"("topology": {"mode": "conforming"} })",
                             R"("topology": {"mode": "conforming"},
  "camera": {"target": [0, 1.5, 2], "yaw": 30, "pitch": -10, "distance": 42, "fov": 25},
  "textures": {"diffuse": "skin.png", "normal": "pores.png"},
  "wrinkles": "wrinkles/model" })");
  auto scene = parse_scene(text, "scene.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_TRUE(scene->camera.has_value());
  EXPECT_EQ(scene->camera->target, glm::dvec3(0, 1.5, 2));
  EXPECT_EQ(scene->camera->yaw, 30.0);
  EXPECT_EQ(scene->camera->pitch, -10.0);
  EXPECT_EQ(scene->camera->distance, 42.0);
  EXPECT_EQ(scene->camera->fov_y, 25.0);
  EXPECT_EQ(scene->diffuse_texture, "skin.png");
  EXPECT_EQ(scene->normal_texture, "pores.png");
  auto again = parse_scene(scene_json(*scene), "scene.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->camera, scene->camera);
  EXPECT_EQ(again->normal_texture, "pores.png");
  EXPECT_EQ(scene->wrinkle_model, "wrinkles/model");
  EXPECT_EQ(again->wrinkle_model, "wrinkles/model");
  EXPECT_TRUE(scene_warnings(text, "scene.json").empty());
  EXPECT_NE(error_of(replace(text, R"("wrinkles/model")", "3")).find("(wrinkles)"), std::string::npos);

  std::string bad_pitch = replace(text, R"("pitch": -10)", R"("pitch": 95)");
  EXPECT_EQ(error_of(bad_pitch), "scene.json:11: camera pitch 95 is outside [-89.9, 89.9] (camera/pitch)");
  std::string bad_key = replace(text, R"("normal": "pores.png")", R"("bump": "pores.png")");
  EXPECT_EQ(error_of(bad_key),
            "scene.json:12: textures: unknown key 'bump' (expected diffuse, normal) (textures/bump)");
}

TEST(Scene, PiecesAndMotionsRoundTripAndNameWhatIsWrong) {
  std::string text = replace(example, R"("topology": {"mode": "conforming"} })",
                             R"("topology": {"mode": "conforming"},
  "motions": [{"name": "jaw", "markers": ["chin", "lip2", "lip3"]}],
  "pieces": [
    {"name": "lower teeth", "vertices": [[100, 199], 205], "motion": "jaw"},
    {"name": "upper teeth", "vertices": [[200, 204]], "motion": "head"},
    {"name": "gums", "vertices": [[300, 399]], "motion": ["jaw", "head"]},
    {"name": "socket", "vertices": [[400, 499]], "motion": {"type": "deformer", "motions": ["jaw", "head"], "falloff": 0.2}},
    {"name": "lashes", "vertices": [[500, 509]], "motion": "deformer"}
  ] })");
  auto scene = parse_scene(text, "scene.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->motions.size(), 1u);
  EXPECT_EQ(scene->motions[0].markers, (std::vector<std::string>{"chin", "lip2", "lip3"}));
  ASSERT_EQ(scene->pieces.size(), 5u);
  EXPECT_EQ(scene->pieces[0].vertices, (std::vector<std::array<int, 2>>{{100, 199}, {205, 205}}));
  EXPECT_EQ(scene->pieces[0].kind, PieceMotion::Kind::rigid);
  EXPECT_EQ(scene->pieces[2].kind, PieceMotion::Kind::blend);
  EXPECT_EQ(scene->pieces[2].motions, (std::vector<std::string>{"jaw", "head"}));
  EXPECT_EQ(scene->pieces[3].kind, PieceMotion::Kind::deformer);
  EXPECT_EQ(scene->pieces[3].falloff, 0.2);
  EXPECT_EQ(scene->pieces[4].kind, PieceMotion::Kind::deformer);
  EXPECT_EQ(scene->pieces[4].motions, (std::vector<std::string>{"head"}));
  auto again = parse_scene(scene_json(*scene), "scene.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->pieces, scene->pieces);
  EXPECT_EQ(again->motions, scene->motions);
  EXPECT_TRUE(scene_warnings(text, "scene.json").empty());

  EXPECT_EQ(error_of(replace(text, R"(["chin", "lip2", "lip3"])", R"(["chin", "lip2", "lipX"])")),
            "scene.json:11: motion 'jaw' names unknown marker 'lipX' (motions/0/markers/2)");
  EXPECT_EQ(error_of(replace(text, R"("motion": "jaw")", R"("motion": "jaws")")),
            "scene.json:13: piece 'lower teeth' names unknown motion 'jaws' (the scene's \"motions\" and "
            "\"head\") (pieces/0/motion)");
  EXPECT_NE(error_of(replace(text, R"(["chin", "lip2", "lip3"])", R"(["chin", "lip2"])")).find("at least 3 markers"),
            std::string::npos);
  // One marker three times is not a rigid motion of three markers.
  EXPECT_EQ(error_of(replace(text, R"(["chin", "lip2", "lip3"])", R"(["chin", "chin", "chin"])")),
            "scene.json:11: motion 'jaw' names marker 'chin' more than once (motions/0/markers/1)");
  EXPECT_NE(error_of(replace(text, R"("name": "upper teeth")", R"("name": "lower teeth")")).find("given twice"),
            std::string::npos);
  EXPECT_NE(
      error_of(replace(text, R"("motion": ["jaw", "head"]})", R"("motion": ["jaw", "jaw"]})")).find("with itself"),
      std::string::npos);
  EXPECT_NE(error_of(replace(text, R"("falloff": 0.2)", R"("falloff": 0)")).find("falloff must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(error_of(replace(text, R"([[300, 399]])", R"([[399, 300]])")).find("piece range [399, 300]"),
            std::string::npos);
  EXPECT_NE(error_of(replace(text, R"("motion": "deformer"})", R"("moves": "deformer"})")).find("needs a \"motion\""),
            std::string::npos);
}

// A piece can name the mesh file's groups (OBJ objects, groups, materials) instead of, or beside, ranges.
TEST(Scene, PiecesNameTheMeshFilesGroups) {
  std::string text = replace(example, R"("topology": {"mode": "conforming"} })",
                             R"("topology": {"mode": "conforming"},
  "pieces": [
    {"name": "teeth", "groups": ["M_Teeth"], "motion": "head"},
    {"name": "tongue", "vertices": [7], "groups": ["Tongue", "Gums"], "motion": "head"}
  ] })");
  auto scene = parse_scene(text, "scene.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->pieces.size(), 2u);
  EXPECT_TRUE(scene->pieces[0].vertices.empty());
  EXPECT_EQ(scene->pieces[0].groups, std::vector<std::string>{"M_Teeth"});
  EXPECT_EQ(scene->pieces[1].groups, (std::vector<std::string>{"Tongue", "Gums"}));
  auto again = parse_scene(scene_json(*scene), "scene.json");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->pieces, scene->pieces);
  EXPECT_EQ(scene_json(*scene).find("\"vertices\": []"), std::string::npos);  // no empty ranges written

  EXPECT_EQ(error_of(replace(text, R"("groups": ["M_Teeth"], )", "")),
            "scene.json:12: piece 'teeth' has no vertices: give \"vertices\" (index ranges) or \"groups\" (the "
            "mesh file's object, group or material names) (pieces/0)");
  EXPECT_EQ(error_of(replace(text, R"(["Tongue", "Gums"])", R"(["Tongue", "Tongue"])")),
            "scene.json:13: piece 'tongue' names group 'Tongue' twice (pieces/1/groups/1)");
  EXPECT_NE(error_of(replace(text, R"(["M_Teeth"])", R"([3])")).find("(pieces/0/groups/0)"), std::string::npos);
}

TEST(Scene, MissingFileIsAnError) {
  auto scene = load_scene(test::temporary_dir() / "none.json");
  ASSERT_FALSE(scene.ok());
  EXPECT_NE(scene.error().message.find("none.json: cannot open"), std::string::npos);
}

// An unknown key holding 40,000 nested arrays (80 KB) is refused at once with its line, not parsed,
// located and written back (each recursing as deep as the file nests).
TEST(Scene, DeeplyNestedValuesAreRefusedWithTheirLine) {
  std::string deep = std::string(example);
  deep.insert(deep.rfind('}'), ",\n  \"extra\":\n" + std::string(40000, '[') + std::string(40000, ']'));
  auto scene = parse_scene(deep, "/data/shots/deep.json");
  ASSERT_FALSE(scene.ok());
  EXPECT_EQ(scene.error().message,
            "/data/shots/deep.json:12: values nested more than 64 levels deep (a scene has a few)");
  EXPECT_TRUE(scene_warnings(deep, "/data/shots/deep.json").empty());
  // Nesting within the limit, in an unknown key, is kept.
  std::string nested = std::string(example);
  nested.insert(nested.rfind('}'), ",\n  \"extra\": " + std::string(20, '[') + std::string(20, ']'));
  EXPECT_TRUE(parse_scene(nested, "/data/shots/nested.json").ok());
}

// A key given twice (the parser keeps the last) is warned about with its line.
TEST(Scene, DuplicateKeysAreWarnedWithTheirLine) {
  std::string twice = std::string(example);
  twice.insert(twice.find("\"mesh\""), "\"units\": \"mm\",\n  ");
  auto scene = parse_scene(twice, "/data/shots/twice.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  EXPECT_EQ(scene->units, "mm");  // the last one
  auto warnings = scene_warnings(twice, "/data/shots/twice.json");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "/data/shots/twice.json:2: key 'units' is given twice; the last one is used");
}

// Keys this version does not read inside the scene's own objects are warned about with their line.
TEST(Scene, UnknownNestedKeysAreWarnedWithTheirLine) {
  std::string nested = replace(example, "\"projection\": {\"type\": \"cylindrical\"}",
                               "\"projection\": {\"type\": \"cylindrical\", \"fov\": 3}");
  nested = replace(nested, "\"mode\": \"conforming\"", "\"mode\": \"conforming\", \"seed\": 1");
  auto parsed = parse_scene(nested, "/data/shots/nested.json");
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  auto warnings = scene_warnings(nested, "/data/shots/nested.json");
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0],
            "/data/shots/nested.json:9: unknown key 'fov' in projection is not used, and not kept when the scene "
            "is saved");
  EXPECT_EQ(warnings[1],
            "/data/shots/nested.json:10: unknown key 'seed' in topology is not used, and not kept when the scene is "
            "saved");
}

}  // namespace
}  // namespace facewarp
