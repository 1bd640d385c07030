// The take formats' table: every row's writer and reader round-trip a take, files are recognised by
// extension (any case, gzipped too), and an unknown one is refused naming the formats.
#include "geometry/take_formats.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace facewarp {
namespace {

MarkerTake small_take() {
  MarkerTake take;
  take.names = {"chin", "nose_tip", "brow_L"};
  take.rate = 60.0;
  take.units = "mm";
  for (int f = 0; f < 4; ++f)
    take.frames.push_back({{1.0 + f, 2.0, 3.0}, {-4.0, 5.5 * f, 6.25}, {7.0, 8.0, -9.0 - 0.5 * f}});
  return take;
}

TEST(TakeFormats, EveryRowWritesWhatItReads) {
  const MarkerTake take = small_take();
  ASSERT_EQ(take_formats().size(), 3u);
  for (const TakeFormat& format : take_formats()) {
    const auto path = test::temporary_dir() / (std::string("take.") + format.name);
    ASSERT_TRUE(format.save(path, take).ok()) << format.name;
    EXPECT_EQ(take_format_of(path), &format);
    auto read = load_take_file(path);
    ASSERT_TRUE(read.ok()) << format.name << ": " << read.error().message;
    EXPECT_EQ(read->names, take.names) << format.name;
    ASSERT_EQ(read->frames.size(), take.frames.size()) << format.name;
    EXPECT_DOUBLE_EQ(read->rate, take.rate) << format.name;
    for (size_t f = 0; f < take.frames.size(); ++f)
      for (size_t m = 0; m < take.names.size(); ++m)
        for (int k = 0; k < 3; ++k)
          EXPECT_NEAR(read->frames[f][m][k], take.frames[f][m][k], 1e-4) << format.name << " " << f << " " << m;
  }
}

TEST(TakeFormats, FilesAreKnownByTheirExtension) {
  EXPECT_STREQ(take_format_of("a/Take 01.TRC")->name, "trc");
  EXPECT_STREQ(take_format_of("take.c3d.gz")->name, "c3d");
  EXPECT_STREQ(take_format_named("csv")->name, "csv");
  EXPECT_EQ(take_format_of("take.fbx"), nullptr);
  EXPECT_STREQ(take_format_to_write("a/Take 01.TRC")->name, "trc");
  EXPECT_EQ(take_format_to_write("take.c3d.gz"), nullptr);  // the writers do not compress
  EXPECT_EQ(take_format_of("trc"), nullptr);
  EXPECT_EQ(take_format_named("TRC"), nullptr);
  EXPECT_EQ(take_format_names(), "trc, c3d or csv");
  EXPECT_EQ(take_format_names(true), ".trc, .c3d or .csv");
  auto unknown = load_take_file("performance.fbx");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message, "performance.fbx: unknown take format (expected .trc, .c3d or .csv)");
}

}  // namespace
}  // namespace facewarp
