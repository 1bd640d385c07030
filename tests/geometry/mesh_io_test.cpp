// Mesh reading: every format keeps the file's vertex count and order, polygons are fanned from their
// first corner, UVs survive, and malformed files are reported with file and line.
#include "geometry/mesh_io.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>

#include <cmath>
#include <cstdint>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "geometry/file_io.h"
#include "test_support.h"

namespace facewarp {
namespace {

std::filesystem::path write(const std::string& name, const std::string& content) {
  auto path = test::temporary_dir() / name;
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

std::string error_of(const std::filesystem::path& path) {
  auto mesh = load_mesh(path);
  EXPECT_FALSE(mesh.ok());
  return mesh.ok() ? "" : mesh.error().message;
}

// A quad and a pentagon sharing an edge, an unreferenced vertex in the middle of the list, UVs.
const char* quad_and_pentagon_obj =
    "# test\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 9 9 9\nv 2 0 0\nv 2.5 0.5 0\nv 2 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
    "f 1/1 2/2 3/3 4/4\n"
    "f 2/2 6/5 7/5 8/5 3/3\n";

TEST(MeshIo, ObjKeepsVertexOrderAndFansPolygons) {
  auto mesh = load_mesh(write("a.obj", quad_and_pentagon_obj));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->positions.size(), 8u);
  EXPECT_EQ(mesh->positions[4], glm::dvec3(9, 9, 9));
  EXPECT_EQ(mesh->positions[6], glm::dvec3(2.5, 0.5, 0));
  EXPECT_EQ(mesh->polygon_count, 2);
  std::vector<std::array<int, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {1, 5, 6}, {1, 6, 7}, {1, 7, 2}};
  EXPECT_EQ(mesh->triangles, expected);
  EXPECT_EQ(mesh->triangle_polygon, (std::vector<int>{0, 0, 1, 1, 1}));
  ASSERT_TRUE(mesh->has_uvs());
  EXPECT_EQ(mesh->corner_uvs[0], glm::dvec2(0, 0));
  EXPECT_EQ(mesh->corner_uvs[4], glm::dvec2(1, 1));
  EXPECT_EQ(mesh->corner_uvs[5], glm::dvec2(0, 1));
  EXPECT_EQ(mesh->corner_uvs[6], glm::dvec2(1, 0));
}

// Headers OpenMesh would loop on forever are rejected first.
TEST(MeshIo, MalformedPlyHeadersAreRejected) {
  using namespace std::string_literals;
  auto path = write("bad.ply", "ply\nformat ascii\t\0\0\0\nelement vertex 3\nend_header\n"s);
  EXPECT_NE(error_of(path).find("bad.ply:2: header line has control characters"), std::string::npos) << error_of(path);
  path = write("version.ply", "ply\nformat ascii 2\nelement vertex 1\nproperty float x\nend_header\n0\n");
  EXPECT_NE(error_of(path).find("version.ply:2: format line must be 'format TYPE 1.0'"), std::string::npos);
  path = write("keyword.ply", "ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n");
  EXPECT_NE(error_of(path).find("keyword.ply:3: unknown header line 'elemnt'"), std::string::npos);
  // Headers on which OpenMesh's parser takes time and memory exponential in their length (a fuzzer's
  // find, fuzz/seeds/mesh/openmesh_header_blowup.ply: 2 KB that took 2 GB): words run together, elements
  // and properties declared again.
  const std::string start = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n";
  path = write("words.ply", start + "property float z #int vperty float xy float x\nend_header\n");
  EXPECT_NE(error_of(path).find("words.ply:6: malformed property line"), std::string::npos) << error_of(path);
  path = write("twice.ply", start + "property float z\nelement face 0\nelement face 0\nend_header\n");
  EXPECT_NE(error_of(path).find("twice.ply:8: element 'face' is declared twice"), std::string::npos) << error_of(path);
  path = write("again.ply", start + "property float y\nend_header\n");
  EXPECT_NE(error_of(path).find("again.ply:6: element 'vertex' has property 'y' twice"), std::string::npos)
      << error_of(path);
  std::string many = start + "property float z\n";
  for (int k = 0; k < 70; ++k) many += "property float extra" + std::to_string(k) + "\n";
  path = write("many.ply", many + "end_header\n");
  EXPECT_NE(error_of(path).find("element 'vertex' has more than 64 properties"), std::string::npos) << error_of(path);
  auto found = read_file(test::source_dir() / "fuzz/seeds/mesh/openmesh_header_blowup.ply");
  ASSERT_TRUE(found.ok());
  path = write("found.ply", found->substr(1));  // the fuzz input's first byte picks the format
  EXPECT_NE(error_of(path).find("found.ply:"), std::string::npos) << error_of(path);
}

// OpenMesh tokenises OBJ lines its own way (control characters, a bare `mtllib`, keywords run into junk):
// it is handed exactly the lines the scan checked. A fuzzed file on which it wrote past its texture
// coordinates (fuzz/seeds/mesh/openmesh_obj_overflow.obj) reads as the three vertices and one face with
// texture coordinates that the file holds, and normals, groups and materials do not disturb a file.
TEST(MeshIo, ObjReachesOpenMeshAsChecked) {
  auto found = read_file(test::source_dir() / "fuzz/seeds/mesh/openmesh_obj_overflow.obj");
  ASSERT_TRUE(found.ok());
  auto fuzzed = load_mesh(write("fuzzed.obj", found->substr(1)));  // the fuzz input's first byte picks the format
  ASSERT_TRUE(fuzzed.ok()) << fuzzed.error().message;
  EXPECT_EQ(fuzzed->positions.size(), 3u);
  ASSERT_EQ(fuzzed->triangles.size(), 1u);
  ASSERT_TRUE(fuzzed->has_uvs());
  EXPECT_EQ(fuzzed->corner_uvs[2], glm::dvec2(1, 1));
  auto dressed = load_mesh(write("dressed.obj",
                                 "mtllib\no head\ng skin\nusemtl M_Face\nv 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0\n"
                                 "vn 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\ns 1\nf -3/-3/1 -2/-2/1 -1/-1/1\n"));
  ASSERT_TRUE(dressed.ok()) << dressed.error().message;
  EXPECT_EQ(dressed->positions[1], glm::dvec3(1, 0, 0));
  EXPECT_EQ(dressed->triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}}));
  EXPECT_EQ(dressed->corner_uvs[1], glm::dvec2(1, 0));
}

// OpenMesh reads OFF streams as text with the counts after the first line, faces one after another:
// counts on the header line, vertex extras and face colours must not shift what it reads, and binary
// OFF (which it would read as text) is refused.
TEST(MeshIo, OffHeadersAndExtrasAreReadAsChecked) {
  using namespace std::string_literals;
  auto inline_counts = load_mesh(write("inline.off",
                                       "COFF 4 2 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n"
                                       "0 1 0 9 9 9\n3 0 1 2 200 10 10\n3 0 2 3 10 200 10\n"));
  ASSERT_TRUE(inline_counts.ok()) << inline_counts.error().message;
  EXPECT_EQ(inline_counts->positions.size(), 4u);
  EXPECT_EQ(inline_counts->positions[2], glm::dvec3(1, 1, 0));
  EXPECT_EQ(inline_counts->triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}}));
  auto binary = write("binary.off", "OFF BINARY\n\x03\0\0\0\x01\0\0\0\0\0\0\0"s);
  EXPECT_NE(error_of(binary).find("binary OFF is not supported"), std::string::npos) << error_of(binary);
  // Found by the mesh fuzzer: a header word that only contains "OFF", then huge counts.
  auto fuzzed = write("fuzzed.off",
                      "\0\0aF\xf7\x03OFFJ\x10\x03"
                      "at BINARY \xff\xff\xff\xff\xff\xff\xff\xdf"
                      "3\n"s);
  EXPECT_NE(error_of(fuzzed).find("fuzzed.off:1: missing OFF header"), std::string::npos) << error_of(fuzzed);
  auto counts_only = write("counts.off", "OFF\n4000000000 1 0\n0 0 0\n");
  EXPECT_NE(error_of(counts_only).find("vertex 1 of 4000000000 missing"), std::string::npos) << error_of(counts_only);
}

TEST(MeshIo, SaveAndLoadRoundTrip) {
  auto mesh = load_mesh(write("a.obj", quad_and_pentagon_obj));
  ASSERT_TRUE(mesh.ok());
  auto path = test::temporary_dir() / "b.obj";
  ASSERT_TRUE(save_obj(path, *mesh).ok());
  auto again = load_mesh(path);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->positions, mesh->positions);
  EXPECT_EQ(again->triangles, mesh->triangles);
  EXPECT_EQ(again->corner_uvs, mesh->corner_uvs);
}

// The one PLY writer: text and binary hold the same mesh (read back through load_mesh, quads kept as
// their two triangles), with colours and named values in the header in order; no faces, no face element.
TEST(MeshIo, PlyWrittenInTextAndBinaryReadsBack) {
  const std::vector<glm::dvec3> positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5}, {2, 0.25, -1}};
  const std::vector<std::vector<int>> faces = {{0, 1, 2, 3}, {1, 4, 2}};
  const std::vector<std::array<uint8_t, 3>> colours(5, {10, 200, 30});
  const std::vector<double> height = {0.5, -1, 2, 0, 3.25};
  PlyContent ply;
  ply.positions = positions;
  ply.colours = colours;
  ply.values = {{"height", height}};
  ply.faces = faces;
  ply.comment = "a test";
  const std::string text = ply_bytes(ply);
  EXPECT_EQ(text.substr(0, text.find("end_header")),
            "ply\nformat ascii 1.0\ncomment a test\nelement vertex 5\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty float "
            "height\nelement face 2\nproperty list uchar int vertex_indices\n");
  EXPECT_NE(text.find("\n2 0.25 -1 10 200 30 3.25\n4 0 1 2 3\n3 1 4 2\n"), std::string::npos) << text;
  for (bool binary : {false, true}) {
    const auto path = write(binary ? "written_binary.ply" : "written_text.ply", ply_bytes(ply, binary));
    auto mesh = load_mesh(path);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message;
    ASSERT_EQ(mesh->positions.size(), positions.size());
    for (size_t v = 0; v < positions.size(); ++v) EXPECT_EQ(mesh->positions[v], positions[v]) << binary;
    EXPECT_EQ(mesh->polygon_count, 2) << binary;
    EXPECT_EQ(mesh->triangles.size(), 3u) << binary;
  }
  PlyContent points;
  points.positions = positions;
  EXPECT_EQ(ply_bytes(points).find("element face"), std::string::npos);
}

TEST(MeshIo, OffPlyAndStl) {
  auto off = load_mesh(write("a.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n7 7 7\n4 0 1 2 3\n3 1 0 4\n"));
  ASSERT_TRUE(off.ok()) << off.error().message;
  EXPECT_EQ(off->positions.size(), 5u);
  EXPECT_EQ(off->triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {1, 0, 4}}));

  auto ply = load_mesh(write("a.ply",
                             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                             "property float z\nproperty float u\nproperty float v\nelement face 1\n"
                             "property list uchar int vertex_indices\nend_header\n"
                             "0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n4 3 0 1 2\n"));
  ASSERT_TRUE(ply.ok()) << ply.error().message;
  EXPECT_EQ(ply->positions[3], glm::dvec3(0, 1, 0));
  EXPECT_EQ(ply->triangles, (std::vector<std::array<int, 3>>{{3, 0, 1}, {3, 1, 2}}));
  ASSERT_TRUE(ply->has_uvs());
  EXPECT_EQ(ply->corner_uvs[0], glm::dvec2(0, 1));

  auto stl = load_mesh(write("a.stl",
                             "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                             "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\n"
                             "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n"));
  ASSERT_TRUE(stl.ok()) << stl.error().message;
  EXPECT_EQ(stl->positions.size(), 4u);  // shared corners merged, numbered by first appearance
  EXPECT_EQ(stl->positions[2], glm::dvec3(0, 1, 0));
  EXPECT_EQ(stl->triangles.size(), 2u);

  // The same square as a binary STL: an 80-byte header, a count, 50 bytes per triangle.
  std::string binary(80, ' ');
  uint32_t count = 2;
  binary.append(reinterpret_cast<const char*>(&count), 4);
  const float facets[2][12] = {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& facet : facets) {
    binary.append(reinterpret_cast<const char*>(facet), sizeof(facet));
    binary.append(2, '\0');
  }
  auto binary_stl = load_mesh(write("binary.stl", binary));
  ASSERT_TRUE(binary_stl.ok()) << binary_stl.error().message;
  EXPECT_EQ(binary_stl->positions.size(), 4u);
  EXPECT_EQ(binary_stl->triangles.size(), 2u);
  EXPECT_EQ(binary_stl->positions[2], glm::dvec3(0, 1, 0));
  // A NaN corner is refused before OpenMesh welds corners by position, naming the triangle and corner.
  std::string with_nan = binary;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(with_nan.data() + 84 + 50 + 12 + 12 * 2 + 4, &nan, 4);
  auto refused = load_mesh(write("nan.stl", with_nan));
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("triangle 1 corner 2 has the coordinate nan"), std::string::npos)
      << refused.error().message;
}

// A star 12-gon (not convex): cut into ears, every triangle turning the polygon's way and the area whole
// (a fan from its first corner flipped 4 of its 10 triangles); a convex quad stays the fan written back
// as one quad.
TEST(MeshIo, ANonConvexPolygonIsCutIntoEarsWithoutFlips) {
  std::string obj;
  const int n = 12;
  double area = 0.0;
  std::vector<glm::dvec2> star;
  for (int k = 0; k < n; ++k) {
    const double r = k % 2 ? 0.4 : 1.0, angle = 2.0 * M_PI * k / n;
    star.push_back({r * std::cos(angle), r * std::sin(angle)});
    obj += fmt::format("v {} {} 0\n", star.back().x, star.back().y);
  }
  for (int k = 0; k < n; ++k) area += 0.5 * (star[k].x * star[(k + 1) % n].y - star[(k + 1) % n].x * star[k].y);
  obj += "f";
  for (int k = 1; k <= n; ++k) obj += fmt::format(" {}", k);
  obj += "\n";
  auto mesh = load_mesh(write("star.obj", obj));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->triangles.size(), 10u);
  double sum = 0.0;
  for (const auto& t : mesh->triangles) {
    const glm::dvec3 &a = mesh->positions[t[0]], &b = mesh->positions[t[1]], &c = mesh->positions[t[2]];
    const double signed_area = 0.5 * glm::cross(b - a, c - a).z;
    EXPECT_GT(signed_area, 0.0);
    sum += signed_area;
  }
  EXPECT_NEAR(sum, area, 1e-6);  // the file's coordinates read as floats
  EXPECT_EQ(mesh->polygon_count, 1);
  // A convex quad: the fan, one polygon when written back.
  auto quad = load_mesh(write("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"));
  ASSERT_TRUE(quad.ok());
  EXPECT_EQ(quad->triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}}));
  EXPECT_EQ(face_corners(*quad).size(), 1u);
  // A polygon whose edges cross, and a non-convex quad: the fan, as the file has it.
  EXPECT_EQ(polygon_triangles(std::vector<glm::dvec3>{{0, 0, 0}, {2, 2, 0}, {2, 0, 0}, {0, 1, 0}, {-1, 0.5, 0}}),
            (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}}));
  EXPECT_EQ(polygon_triangles(std::vector<glm::dvec3>{{0, 0, 0}, {2, 0, 0}, {0.5, 0.5, 0}, {0, 2, 0}}),
            (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}}));
}

// Three triangles on one edge: OpenMesh duplicates vertices to stay manifold; they map back.
TEST(MeshIo, NonManifoldFileKeepsItsVertices) {
  auto mesh = load_mesh(write("nm.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 2 5\n"));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 5u);
  EXPECT_EQ(mesh->triangles, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 1, 3}, {0, 1, 4}}));
  // A face given twice, over two file vertices at one position: the copies OpenMesh makes keep the
  // file's own vertices (not whichever vertex is at the same place).
  auto twice = load_mesh(write("twice.obj", "v 0 0 0\nv 1 0 0\nv 0 0 0\nv 0 1 0\nf 1 2 4\nf 3 2 4\nf 3 2 4\n"));
  ASSERT_TRUE(twice.ok()) << twice.error().message;
  EXPECT_EQ(twice->triangles, (std::vector<std::array<int, 3>>{{0, 1, 3}, {2, 1, 3}, {2, 1, 3}}));
}

TEST(MeshIo, MalformedFilesNameFileAndLine) {
  auto bad_index = write("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  EXPECT_EQ(error_of(bad_index),
            bad_index.string() + ":4: face refers to vertex 7 but only 3 vertices are defined so far");
  auto bad_number = write("bad_number.obj", "v 0 0 0\nv 1 0 x\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(error_of(bad_number), bad_number.string() + ":2: vertex coordinate 'x' is not a finite number within ±1e9");
  EXPECT_NE(error_of(write("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).find(":1: vertex coordinate"),
            std::string::npos);
  EXPECT_NE(error_of(write("empty.obj", "")).find("no vertices"), std::string::npos);
  EXPECT_NE(error_of(write("nofaces.obj", "v 0 0 0\n")).find("no faces"), std::string::npos);
  EXPECT_NE(
      error_of(write("bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")).find(":6: face 0 refers to vertex '9'"),
      std::string::npos);
  EXPECT_NE(error_of(write("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n")).find("vertex 2 of 3 missing"),
            std::string::npos);
  EXPECT_NE(error_of(write("garbage.ply", "garbage")).find(":1: missing 'ply' magic line"), std::string::npos);
  EXPECT_NE(error_of(write("truncated.ply",
                           "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
                           "property float y\nproperty float z\nend_header\n\x01\x02"))
                .find("truncated"),
            std::string::npos);
  EXPECT_NE(error_of(write("short.stl", "not an stl")).find("too short"), std::string::npos);
  // Raw floats that no text scan reads: a NaN in a binary PLY, in an ASCII STL, a huge value.
  {
    std::string ply =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    float coordinates[9] = {0, 0, 0, 1, 0, 0, 0, std::nanf(""), 0};
    ply.append(reinterpret_cast<const char*>(coordinates), sizeof(coordinates));
    unsigned char count = 3;
    int indices[3] = {0, 1, 2};
    ply.append(reinterpret_cast<const char*>(&count), 1);
    ply.append(reinterpret_cast<const char*>(indices), sizeof(indices));
    EXPECT_NE(error_of(write("nan.ply", ply)).find("vertex 2 has the coordinate nan"), std::string::npos)
        << error_of(write("nan.ply", ply));
  }
  EXPECT_NE(error_of(write("nan.stl",
                           "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                           "vertex 0 nan 0\nendloop\nendfacet\nendsolid t\n"))
                .find("not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of(write("huge.obj", "v 0 0 0\nv 1e200 0 0\nv 0 1 0\nf 1 2 3\n"))
                .find(":2: vertex coordinate '1e200' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of(write("a.fbx", "x")).find("unknown mesh format '.fbx'"), std::string::npos);
  EXPECT_NE(error_of(test::temporary_dir() / "missing.obj").find("cannot open"), std::string::npos);
}

// A face that repeats a vertex or points past the vertices is refused with where it is, whatever the
// format (OpenMesh would drop it without a word); binary PLY lists are read as the header declares them.
TEST(MeshIo, DegenerateAndDanglingFacesAreRefusedWithWhereTheyAre) {
  auto obj = write("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 2 2 3\n");
  EXPECT_EQ(error_of(obj), obj.string() + ":5: face repeats vertex 2 (a degenerate face)");
  auto off = write("degenerate.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 1\n");
  EXPECT_NE(error_of(off).find("face 1 repeats vertex 1"), std::string::npos) << error_of(off);
  auto ascii_ply = write("degenerate.ply",
                         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                         "0 0 0\n1 0 0\n0 1 0\n3 0 2 2\n");
  EXPECT_NE(error_of(ascii_ply).find(":13: face repeats vertex 2"), std::string::npos) << error_of(ascii_ply);
  auto binary_ply = [](const std::vector<int>& face, bool big_endian) {
    std::string ply = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                      " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    auto put = [&](const void* data, size_t size) {
      std::string bytes(static_cast<const char*>(data), size);
      if (big_endian) std::reverse(bytes.begin(), bytes.end());
      ply += bytes;
    };
    const float coordinates[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    for (float c : coordinates) put(&c, 4);
    const unsigned char count = static_cast<unsigned char>(face.size());
    ply.push_back(static_cast<char>(count));
    for (int index : face) put(&index, 4);
    return ply;
  };
  EXPECT_NE(error_of(write("dangling.ply", binary_ply({0, 1, 7}, false))).find("face 0 refers to vertex 7 (file has 3"),
            std::string::npos)
      << error_of(write("dangling.ply", binary_ply({0, 1, 7}, false)));
  EXPECT_NE(error_of(write("dangling_be.ply", binary_ply({0, -1, 2}, true))).find("face 0 refers to vertex -1"),
            std::string::npos);
  EXPECT_NE(error_of(write("repeat.ply", binary_ply({0, 1, 1}, false))).find("face 0 repeats vertex 1"),
            std::string::npos);
  auto good = load_mesh(write("good_be.ply", binary_ply({0, 1, 2}, true)));
  ASSERT_TRUE(good.ok()) << good.error().message;
  EXPECT_EQ(good->positions[1], glm::dvec3(1, 0, 0));
  EXPECT_FALSE(good->has_uvs());
}

// UVs only where the file has them on every face: none from STL or OFF, and a file that gives some faces
// texture coordinates and not others is refused rather than given made-up ones.
TEST(MeshIo, TextureCoordinatesOnlyWhereTheFileHasThem) {
  auto stl = load_mesh(write("uvless.stl",
                             "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                             "endloop\nendfacet\nendsolid t\n"));
  ASSERT_TRUE(stl.ok()) << stl.error().message;
  EXPECT_FALSE(stl->has_uvs());
  EXPECT_EQ(obj_text(*stl).find("vt "), std::string::npos);
  auto normals_only = load_mesh(write("normals.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n"));
  ASSERT_TRUE(normals_only.ok()) << normals_only.error().message;
  EXPECT_FALSE(normals_only->has_uvs());
  auto mixed = write("mixed.obj",
                     "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
                     "f 1/1 2/2 3/3\nf 1//1 3//1 4//1\n");
  EXPECT_EQ(error_of(mixed), mixed.string() +
                                 ":10: face has no texture coordinates while the face on line 9 has; give every face "
                                 "texture coordinates or none");
}

// Written back, the file's polygons stay polygons (a quad is one `f` line of four corners), with their UVs.
TEST(MeshIo, ObjOutputKeepsThePolygons) {
  auto mesh = load_mesh(write("polygons.obj", quad_and_pentagon_obj));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const std::string text = obj_text(*mesh);
  EXPECT_NE(text.find("\nf 1/1 2/2 3/3 4/4\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nf 2/2 6/5 7/5 8/5 3/3\n"), std::string::npos) << text;
  auto again = load_mesh(write("polygons_again.obj", text));
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->triangles, mesh->triangles);
  EXPECT_EQ(again->triangle_polygon, mesh->triangle_polygon);
  EXPECT_EQ(again->corner_uvs, mesh->corner_uvs);
  // Triangles that are not one polygon's fan (a subdivided mesh) are written as triangles.
  Mesh split = subdivide_midpoint(*mesh);
  auto reread = load_mesh(write("split.obj", obj_text(split)));
  ASSERT_TRUE(reread.ok()) << reread.error().message;
  EXPECT_EQ(reread->triangles, split.triangles);
}

// OBJ objects, groups and materials: each face in the group of each kind that precedes it, a name given
// again continuing its group, a bare `g` ending the group; written back where they change, read back equal.
TEST(MeshIo, ObjObjectsGroupsAndMaterialsAreKept) {
  const char* text =
      "mtllib head.mtl\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 0 0\n"
      "o Head\ng skin\nusemtl M_Face\n"
      "f 1 2 3 4\n"
      "s 1\ng lips upper\n"
      "f 2 5 6 3\n"
      "o Teeth\ng\nusemtl M_Teeth\n"
      "f 5 7 6\n"
      "usemtl M_Face\n"
      "f 1 2 5\n";
  auto mesh = load_mesh(write("groups.obj", text));
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  using Kind = FaceGroup::Kind;
  const std::vector<FaceGroup> expected = {{Kind::object, "Head", {0, 1}},        {Kind::group, "skin", {0}},
                                           {Kind::material, "M_Face", {0, 1, 3}}, {Kind::group, "lips upper", {1}},
                                           {Kind::object, "Teeth", {2, 3}},       {Kind::material, "M_Teeth", {2}}};
  EXPECT_EQ(mesh->face_groups, expected);
  EXPECT_EQ(group_names(*mesh), (std::vector<std::string>{"Head", "skin", "M_Face", "lips upper", "Teeth", "M_Teeth"}));
  EXPECT_EQ(group_vertices(*mesh, "Teeth"), (std::vector<int>{0, 1, 4, 5, 6}));
  EXPECT_EQ(group_vertices(*mesh, "M_Face"), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(group_vertices(*mesh, "lips upper"), (std::vector<int>{1, 2, 4, 5}));
  EXPECT_TRUE(group_vertices(*mesh, "nothing").empty());

  const std::string written = obj_text(*mesh);
  EXPECT_NE(written.find("o Head\ng skin\nusemtl M_Face\nf 1 2 3 4\ng lips upper\nf 2 5 6 3\n"), std::string::npos)
      << written;
  EXPECT_NE(written.find("o Teeth\ng\nusemtl M_Teeth\nf 5 7 6\nusemtl M_Face\nf 1 2 5\n"), std::string::npos)
      << written;
  auto again = load_mesh(write("groups_again.obj", written));
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->face_groups, mesh->face_groups);
  EXPECT_EQ(again->triangles, mesh->triangles);

  // Groups first named in another order than they are written, and faces after a bare keyword (in no
  // group of that kind), read back the same.
  auto reordered = load_mesh(write("reordered.obj",
                                   "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ng skin\nusemtl M_Face\n"
                                   "o Head\nf 1 2 3\nusemtl\no\nf 2 4 3\n"));
  ASSERT_TRUE(reordered.ok()) << reordered.error().message;
  EXPECT_EQ(obj_text(*reordered).substr(obj_text(*reordered).find("o Head")),
            "o Head\ng skin\nusemtl M_Face\nf 1 2 3\no\nusemtl\nf 2 4 3\n");
  auto reread = load_mesh(write("reordered_again.obj", obj_text(*reordered)));
  ASSERT_TRUE(reread.ok());
  for (const FaceGroup& group : reordered->face_groups)
    EXPECT_NE(std::find(reread->face_groups.begin(), reread->face_groups.end(), group), reread->face_groups.end())
        << group.name;
  EXPECT_EQ(reread->face_groups.size(), 3u);

  // Formats without groups, and an OBJ without any, have none; a group with no faces is not listed.
  auto plain = load_mesh(write("plain.obj", quad_and_pentagon_obj));
  ASSERT_TRUE(plain.ok());
  EXPECT_TRUE(plain->face_groups.empty());
  auto empty_group = load_mesh(write("empty_group.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ng unused\ng used\nf 1 2 3\n"));
  ASSERT_TRUE(empty_group.ok());
  EXPECT_EQ(group_names(*empty_group), std::vector<std::string>{"used"});
  EXPECT_NE(error_of(write("long_name.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ng " + std::string(300, 'x') + "\nf 1 2 3\n"))
                .find("long_name.obj:4: 'g' name is longer than 256 characters"),
            std::string::npos);
}

// ICT's head names its parts by material: the teeth, the gums and tongue, the eyes.
TEST(MeshIo, IctHeadMaterialsAreGroups) {
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  auto mesh = load_mesh(test::data_dir() / "ict/generic_neutral_mesh.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  const std::vector<std::string> names = group_names(*mesh);
  ASSERT_EQ(names.size(), 12u);
  EXPECT_EQ(names[0], "M_Face");
  EXPECT_EQ(names[3], "M_Teeth");
  const std::vector<int> gums = group_vertices(*mesh, "M_GumsTongue");
  ASSERT_FALSE(gums.empty());
  EXPECT_EQ(gums.front(), 14062);
  EXPECT_EQ(gums.back(), 17038);
  EXPECT_EQ(gums.size(), 17038u - 14062u + 1u);
  const std::vector<int> teeth = group_vertices(*mesh, "M_Teeth");  // upper and lower
  EXPECT_EQ(teeth.front(), 17039);
  EXPECT_EQ(teeth.back(), 21450);
}

TEST(MeshIo, IctNeutralHeadKeepsItsVertices) {
  FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  auto mesh = load_mesh(test::data_dir() / "ict/generic_neutral_mesh.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 26719u);
  EXPECT_EQ(mesh->polygon_count, 26384);
  EXPECT_TRUE(mesh->has_uvs());
  // The first vertex of the file, as written there.
  EXPECT_NEAR(mesh->positions[0].y, -2.48251, 1e-5);
}

TEST(MeshIo, GzippedMeshes) {
  FACEWARP_REQUIRE_DATA("ict/expressions/jawOpen.obj.gz");
  auto mesh = load_mesh(test::data_dir() / "ict/expressions/jawOpen.obj.gz");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 26719u);
  EXPECT_NE(error_of(write("broken.obj.gz", "\x1f\x8b not really")).find("not a complete gzip file"),
            std::string::npos);
}

TEST(MeshIo, MediaPipeCanonicalFace) {
  FACEWARP_REQUIRE_DATA("meshes/mediapipe/canonical_face_model.obj");
  auto mesh = load_mesh(test::data_dir() / "meshes/mediapipe/canonical_face_model.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_EQ(mesh->positions.size(), 468u);
  EXPECT_EQ(mesh->triangles.size(), 898u);
  EXPECT_NEAR(mesh->positions[0].z, 5.979507, 1e-5);
}

}  // namespace
}  // namespace facewarp
