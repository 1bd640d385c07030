// A head nobody prepared, set up in a real X window (Xvfb) with the mouse and keys only: ICT identity000
// written as a bare OBJ, the units confirmed, the template from 9 landmark clicks, the real AnimFace
// JawMoCap take (its own names and places) attached with no name typed, made the scene's markers, bound
// and played: at most 20 actions from import to playing.
#include <cstdio>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/studio_session.h"
#include "geometry/mesh_io.h"
#include "test_support.h"
#include "ui/window_studio.h"

namespace facewarp {
namespace {

using json = nlohmann::json;
using test::WindowStudio;

TEST(UnpreparedHeadWindow, FromABareHeadToPlayingARealTakeInTwentyActions) {
  FACEWARP_REQUIRE_WINDOW_TOOLS();
  FACEWARP_REQUIRE_DATA("ict/identities/identity000.obj.gz");
  FACEWARP_REQUIRE_DATA("mocap/animface/JawMoCap.trc");
  const auto dir = test::temporary_dir();
  auto head = load_mesh(test::data_dir() / "ict/identities/identity000.obj.gz");
  ASSERT_TRUE(head.ok()) << head.error().message;
  ASSERT_TRUE(save_obj(dir / "identity000.obj", *head).ok());
  // Where a rigger clicks each landmark (scenes/ict_neutral.json's markers of those names).
  const std::map<std::string, int> landmarks = {{"eye_outer_R", 1507},  {"eye_inner_R", 1528}, {"eye_inner_L", 3742},
                                                {"eye_outer_L", 3721},  {"nose_tip", 4857},    {"lip_corner_R", 5708},
                                                {"lip_corner_L", 6213}, {"chin", 968},         {"forehead_mid", 973}};
  WindowStudio studio({(dir / "identity000.obj").string()}, dir / "probe.json");

  // Import: the units prompt confirmed; the template from the landmark clicks the studio asks for.
  ASSERT_FALSE(studio.wait_for_button("cm (guessed)", 60).is_null()) << "no units prompt";
  studio.click_button("cm (guessed)");
  studio.click_button("Place template");
  json state = studio.wait_for([](const json& s) { return !s["landmark"].get<std::string>().empty(); });
  ASSERT_FALSE(state.is_null()) << "the studio did not ask for landmarks: " << studio.probe()["message"] << " "
                                << studio.probe()["buttons"].dump();
  for (int k = 0; k < 20 && !state["landmark"].get<std::string>().empty(); ++k) {
    const std::string name = state["landmark"].get<std::string>();
    ASSERT_TRUE(landmarks.count(name)) << name;
    auto pixel = WindowStudio::screen(state, head->positions[static_cast<size_t>(landmarks.at(name))]);
    ASSERT_TRUE(pixel.has_value()) << name;
    studio.click(pixel->x, pixel->y);
    state = studio.wait_for([&](const json& s) { return s["landmark"].get<std::string>() != name; });
    ASSERT_FALSE(state.is_null()) << "the click on " << name << " was not taken";
  }
  state = studio.wait_for([](const json& s) { return s["markers"].size() > 50; }, 60);
  ASSERT_FALSE(state.is_null()) << "the template's markers did not appear: " << studio.probe()["message"];

  // The take: its path typed, attached; its markers paired by place, then made the scene's own.
  studio.click_button("tab Animation");
  studio.click_button("take file");
  studio.type((test::data_dir() / "mocap/animface/JawMoCap.trc").string());
  studio.click_button("Attach take");
  state = studio.wait_for([](const json& s) { return s["message"].get<std::string>().starts_with("take "); }, 60);
  ASSERT_FALSE(state.is_null()) << "the take was not attached: " << studio.probe()["message"];
  const std::string attached = state["message"].get<std::string>();
  std::fprintf(stderr, "%s\n", attached.c_str());
  EXPECT_NE(attached.find("by place"), std::string::npos) << attached;
  EXPECT_NE(attached.find(" apart on average"), std::string::npos) << attached;
  // The mapping editor lists the take's markers with the scene markers they drive.
  ASSERT_FALSE(studio.wait_for_button("take marker Mouth_DownL", 30).is_null()) << "no mapping editor";
  studio.click_button("Markers from the take");
  state = studio.wait_for(
      [](const json& s) { return s["message"].get<std::string>().starts_with("the take's layout"); }, 60);
  ASSERT_FALSE(state.is_null()) << "the markers were not made the take's: " << studio.probe()["message"];

  // Bind and play.
  studio.click_button("tab Binding");
  studio.click_button("Bind");
  state = studio.wait_for([](const json& s) { return s["bound"].get<bool>(); }, 120);
  ASSERT_FALSE(state.is_null()) << "the studio did not bind: " << studio.probe()["message"];
  state = studio.play_with_space(10, 30);
  ASSERT_FALSE(state.is_null()) << "the take does not play: " << studio.probe()["message"];
  const int actions = studio.clicks() + studio.keys() + (studio.characters() > 0 ? 1 : 0);
  std::fprintf(stderr, "from import to playing: %d clicks, %d keys and one typed path: %d actions\n", studio.clicks(),
               studio.keys(), actions);
  EXPECT_LE(actions, 20);
  studio.key("ctrl+s");
  state = studio.wait_for([](const json& s) { return !s["dirty"].get<bool>(); });
  ASSERT_FALSE(state.is_null()) << "not saved: " << studio.probe()["message"];
  studio.stop();
  // The saved scene keeps the take, its retargeting and the table that pairs its markers.
  auto saved = load_scene(dir / "identity000.json");
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_TRUE(
      std::filesystem::equivalent(saved->resolve(saved->animation), test::data_dir() / "mocap/animface/JawMoCap.trc"))
      << saved->animation;
  EXPECT_TRUE(saved->animation_options.retarget.has_value());
  EXPECT_GE(saved->animation_options.names.size(), 30u);
}

}  // namespace
}  // namespace facewarp
