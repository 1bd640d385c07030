// The real facial capture JawMoCap.trc (AnimFace: 41 markers on a performer, 60 Hz, cm) retargeted onto
// the ICT head by scenes/ict_jawmocap.json: stabilised, retargeted through the scene's name map and
// played through BIDS. Checks the figures docs/MOCAP.md reports, that the neutral frame reproduces the
// rest mesh, that the jaw opening reaches the model at the model's scale, and that gaps cut into the
// real trajectories are filled close to what was measured.
#include <cmath>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "app/pipeline.h"
#include "app/scene_animation.h"
#include "geometry/bids_deformer.h"
#include "geometry/gap_fill.h"
#include "test_support.h"

namespace facewarp {
namespace {

const char* const take_file = "mocap/animface/JawMoCap.trc";

class JawMoCap : public ::testing::Test {
 protected:
  void SetUp() override {
    FACEWARP_REQUIRE_DATA(take_file);
    FACEWARP_REQUIRE_DATA("ict/generic_neutral_mesh.obj");
  }
  static const ScenePipeline& pipeline() {
    static auto loaded = run_pipeline(test::source_dir() / "scenes/ict_jawmocap.json", Stage::binding);
    EXPECT_TRUE(loaded.ok()) << loaded.error().message;
    return *loaded;
  }
  static const SceneAnimation& animation() {
    static auto loaded = load_scene_animation(pipeline().scene, pipeline().topology.markers.positions);
    EXPECT_TRUE(loaded.ok()) << loaded.error().message;
    return *loaded;
  }
  static int scene_marker(const std::string& name) { return pipeline().scene.marker_index(name); }
  static int take_marker(const std::string& name) { return animation().performer.marker_index(name); }
};

TEST_F(JawMoCap, EveryTakeMarkerDrivesAModelMarker) {
  const SceneAnimation& a = animation();
  EXPECT_EQ(a.frame_count(), 1590);
  EXPECT_EQ(a.take.rate, 60.0);
  EXPECT_EQ(a.take.names.size(), 100u);
  EXPECT_TRUE(a.unused.empty());
  EXPECT_EQ(std::count_if(a.source.begin(), a.source.end(), [](int m) { return m >= 0; }), 41);
  EXPECT_TRUE(a.filled.empty());  // the capture has no gaps
  EXPECT_EQ(a.source[scene_marker("chin_mid")], take_marker("Chin"));
  EXPECT_EQ(a.source[scene_marker("chin")], -1);  // completed from the retargeted markers
}

TEST_F(JawMoCap, HeadMotionRemoved) {
  const HeadMotion& motion = *animation().head_motion;
  std::vector<std::string> stable;
  for (int m : motion.stable_markers) stable.push_back(animation().performer.names[m]);
  EXPECT_EQ(stable, (std::vector<std::string>{"ForeHead_M", "ForeHead_L", "ForeHead_R", "NoseTop"}));
  // The figures of docs/MOCAP.md.
  EXPECT_NEAR(motion.max_rotation_degrees, 4.49, 0.005);
  EXPECT_NEAR(motion.mean_rotation_degrees, 1.43, 0.005);
  EXPECT_NEAR(motion.max_translation, 0.872, 0.0005);
  EXPECT_NEAR(motion.mean_translation, 0.425, 0.0005);
  // The forehead and nose bridge stay rigid to within 1.7 mm over the whole take.
  EXPECT_LT(motion.max_stable_residual, 0.17);
  // Stabilised, the stable markers' centroid stays put.
  const auto& frames = animation().performer.frames;
  glm::dvec3 reference(0.0);
  for (int m : motion.stable_markers) reference += frames[0][m];
  for (const auto& frame : frames) {
    glm::dvec3 centre(0.0);
    for (int m : motion.stable_markers) centre += frame[m];
    EXPECT_LT(glm::distance(centre, reference) / 4.0, 1e-9);
  }
}

TEST_F(JawMoCap, NeutralFrameReproducesTheModel) {
  const RetargetResult& retarget = *animation().retarget;
  EXPECT_LT(retarget.neutral_max_distance, 1e-9);
  // The performer's face is not an affine image of the ICT head's: the radial part takes up 0.84 cm on
  // average, 1.7 cm at most.
  EXPECT_NEAR(retarget.affine_mean_distance, 0.836, 0.001);
  EXPECT_NEAR(retarget.affine_max_distance, 1.69, 0.005);
  const auto& rest = pipeline().topology.markers.positions;
  double worst = 0.0;
  for (size_t m = 0; m < rest.size(); ++m)
    worst = std::max(worst, glm::distance(animation().take.frames[0][m], rest[m]));
  EXPECT_LT(worst, 1e-9);

  BidsDeformer deformer(pipeline().surface->surface, pipeline().binding->binding, pipeline().mesh,
                    pipeline().surface->offsets);
  deformer.deform(animation().take.frames[0]);
  const auto& mesh = pipeline().mesh.positions;
  glm::dvec3 lo(1e30), hi(-1e30);
  for (int v = 0; v <= 9408; ++v) {
    lo = glm::min(lo, mesh[v]);
    hi = glm::max(hi, mesh[v]);
  }
  double mesh_error = 0.0;
  for (size_t v = 0; v < mesh.size(); ++v)
    mesh_error = std::max(mesh_error, glm::distance(deformer.positions()[v], mesh[v]));
  EXPECT_LT(mesh_error, 1e-6 * glm::distance(lo, hi));
}

TEST_F(JawMoCap, JawOpeningReachesTheModelAtItsScale) {
  // Frame 441: the mouth at its widest. Mouth opening = upper lip to lower lip, stabilised.
  const SceneAnimation& a = animation();
  const int open = 441 - a.take.first_frame;
  auto gap = [](const std::vector<glm::dvec3>& frame, int upper, int lower) {
    return glm::distance(frame[upper], frame[lower]);
  };
  const auto& performer = a.performer.frames;
  double performer_opening = gap(performer[open], take_marker("Mouth_Up"), take_marker("Mouth_Down")) -
                             gap(performer[0], take_marker("Mouth_Up"), take_marker("Mouth_Down"));
  const auto& model = a.take.frames;
  double model_opening = gap(model[open], scene_marker("lip_upper_mid"), scene_marker("lip_lower_mid")) -
                         gap(model[0], scene_marker("lip_upper_mid"), scene_marker("lip_lower_mid"));
  // The performer's mouth is 7.28 cm wide at rest, the model's 5.07 cm: the opening scales with it.
  double width_ratio = glm::distance(model[0][scene_marker("lip_corner_L")], model[0][scene_marker("lip_corner_R")]) /
                       glm::distance(performer[0][take_marker("Mouth_Lend")], performer[0][take_marker("Mouth_Rend")]);
  EXPECT_NEAR(width_ratio, 0.70, 0.01);
  EXPECT_GT(performer_opening, 3.5);
  EXPECT_NEAR(model_opening / performer_opening, width_ratio, 0.15 * width_ratio);
  // The forehead does not follow the jaw.
  for (const char* name : {"forehead_mid", "forehead_top", "forehead_outer_L", "nose_bridge"})
    EXPECT_LT(glm::distance(model[open][scene_marker(name)], model[0][scene_marker(name)]), 0.2) << name;
  EXPECT_GT(model[0][scene_marker("chin_mid")].y - model[open][scene_marker("chin_mid")].y, 1.5);
}

TEST_F(JawMoCap, GapsCutIntoTheCaptureAreFilledCloseToTheMeasurement) {
  MarkerTake take = animation().performer;  // stabilised, no gaps
  const MarkerTake truth = take;
  const double nan = std::nan("");
  const int forehead = take_marker("ForeHead_L"), chin = take_marker("Chin"), cheek = take_marker("Lcheek_Up");
  for (int f = 300; f < 360; ++f) take.frames[f][forehead] = glm::dvec3(nan);  // long: rigid
  for (int f = 380; f < 386; ++f) take.frames[f][chin] = glm::dvec3(nan);      // short, while the jaw opens: spline
  for (int f = 0; f < 30; ++f) take.frames[f][cheek] = glm::dvec3(nan);        // at the start: rigid
  auto filled = fill_gaps(take, {.max_spline_gap = 10, .rigid_neighbours = 4});
  ASSERT_EQ(filled.size(), 3u);
  auto worst = [&](int marker, int first, int last) {
    double error = 0.0;
    for (int f = first; f < last; ++f)
      error = std::max(error, glm::distance(take.frames[f][marker], truth.frames[f][marker]));
    return error;
  };
  // By marker: ForeHead_L, Lcheek_Up, Chin.
  EXPECT_EQ(filled[0].method, GapFillMethod::rigid);
  EXPECT_EQ(filled[1].method, GapFillMethod::rigid);
  EXPECT_EQ(filled[2].method, GapFillMethod::spline);
  // Within a millimetre of what was measured.
  EXPECT_LT(worst(forehead, 300, 360), 0.1);  // cm
  EXPECT_LT(worst(chin, 380, 386), 0.1);
  EXPECT_LT(worst(cheek, 0, 30), 0.1);
}

}  // namespace
}  // namespace facewarp
