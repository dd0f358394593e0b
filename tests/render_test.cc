// Tests of hyperfit_render: offscreen rendering, markers, figures, PNG files and MP4s.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/render/image.h"
#include "hyperfit/render/renderer.h"
#include "hyperfit/render/video.h"
#include "test_util.h"

// Mesa's OSMesa keeps a small record (~200 bytes) for each context's buffer for the life of
// the process (libOSMesa.so.8, Mesa 22): not ours to fix. Read by LeakSanitizer in sanitizer
// builds; unused otherwise.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace hyperfit {
namespace {

constexpr int kW = 320, kH = 240;

bool Exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

std::string ModelsDir() {
#ifdef HYPERFIT_SOURCE_DIR
  return std::string(HYPERFIT_SOURCE_DIR) + "/models";
#else
  std::string f = __FILE__;  // .../tests/render_test.cc
  const size_t slash = f.find_last_of('/');
  f = slash == std::string::npos ? std::string(".") : f.substr(0, slash);
  return f + "/../models";
#endif
}

// a few capsules along +x from 0 to 36, like the generated snake, in case models/ is absent
const char* kInlineModel = R"(
<mujoco model="capsules">
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 50" dir="0 0 -1" directional="true"/>
    <geom type="plane" pos="0 0 -10" size="0 0 0.05" rgba="0.9 0.9 0.9 1"/>
    <geom type="capsule" fromto="0 0 0 9 0 0" size="0.5" rgba="0.2 0.45 0.85 1"/>
    <geom type="capsule" fromto="9 0 0 18 0 0" size="0.5" rgba="0.85 0.85 0.85 1"/>
    <geom type="capsule" fromto="18 0 0 27 0 0" size="0.5" rgba="0.2 0.45 0.85 1"/>
    <geom type="capsule" fromto="27 0 0 36 0 0" size="0.5" rgba="0.85 0.85 0.85 1"/>
    <camera name="top" pos="18 0 60"/>
  </worldbody>
</mujoco>)";

class RenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    InstallMujocoHandlers();
    const std::string scene = ModelsDir() + "/scene.xml";
    model_ = Exists(scene) ? LoadModel(scene).release()
                           : LoadModelFromString(kInlineModel).release();
    data_ = mj_makeData(model_);
    mj_forward(model_, data_);
  }
  static void TearDownTestSuite() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
    data_ = nullptr;
    model_ = nullptr;
  }
  // free camera looking horizontally along +y at the middle of the snake
  static CameraSpec SideCamera(double elevation = 0) {
    CameraSpec cam;
    cam.lookat = Eigen::Vector3d(18, 0, 0);
    cam.distance = 40;
    cam.azimuth = 90;
    cam.elevation = elevation;
    return cam;
  }
  static const unsigned char* Pixel(const Image& img, int x, int y) {
    return &img.rgb[3 * (static_cast<size_t>(y) * img.width + x)];
  }
  static bool Red(const unsigned char* p) { return p[0] > 150 && p[1] < 90 && p[2] < 90; }
  // mean row of the red pixels, or -1 if there are none
  static double MeanRedRow(const Image& img) {
    double sum = 0;
    long n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        if (Red(Pixel(img, x, y))) {
          sum += y;
          ++n;
        }
    return n ? sum / n : -1;
  }
  static Marker RedSphere(const Eigen::Vector3d& pos, double radius) {
    Marker mk;
    mk.type = mjGEOM_SPHERE;
    mk.pos = pos;
    mk.size = Eigen::Vector3d::Constant(radius);
    mk.rgba = {1, 0, 0, 1};
    return mk;
  }

  static mjModel* model_;
  static mjData* data_;
};
mjModel* RenderTest::model_ = nullptr;
mjData* RenderTest::data_ = nullptr;

using test::TempDir;

TEST_F(RenderTest, ImageIsNotBlankAndHasRequestedSize) {
  OffscreenRenderer r(model_, kW, kH);
  const Image img = r.Render(data_, SideCamera(-20), {});
  ASSERT_EQ(img.width, kW);
  ASSERT_EQ(img.height, kH);
  ASSERT_EQ(img.rgb.size(), 3u * kW * kH);
  EXPECT_GT(img.Variance(), 100.0);
}

TEST(ImageTest, VarianceOfUniformImageIsZero) {
  Image img;
  img.width = 4;
  img.height = 3;
  img.rgb.assign(36, 77);
  EXPECT_DOUBLE_EQ(img.Variance(), 0.0);
  img.rgb[0] = 0;
  EXPECT_GT(img.Variance(), 0.0);
  EXPECT_DOUBLE_EQ(Image().Variance(), 0.0);
}

TEST_F(RenderTest, MarkerAtLookatColoursTheCentre) {
  OffscreenRenderer r(model_, kW, kH);
  const CameraSpec cam = SideCamera(-20);
  const Image plain = r.Render(data_, cam, {});
  EXPECT_FALSE(Red(Pixel(plain, kW / 2, kH / 2)));
  const Image marked = r.Render(data_, cam, {RedSphere(cam.lookat, 3.0)});
  const unsigned char* c = Pixel(marked, kW / 2, kH / 2);
  EXPECT_TRUE(Red(c)) << "centre pixel " << int(c[0]) << "," << int(c[1]) << "," << int(c[2]);
  // the corners are far from the sphere and must not change
  for (int y : {2, kH - 3})
    for (int x : {2, kW - 3})
      for (int k = 0; k < 3; ++k) EXPECT_EQ(Pixel(plain, x, y)[k], Pixel(marked, x, y)[k]);
}

TEST_F(RenderTest, RowsAreTopDown) {
  OffscreenRenderer r(model_, kW, kH);
  const CameraSpec cam = SideCamera(0);  // horizontal: world +z is up in the picture
  const double above = MeanRedRow(r.Render(data_, cam, {RedSphere({18, 0, 6}, 1.5)}));
  const double below = MeanRedRow(r.Render(data_, cam, {RedSphere({18, 0, -6}, 1.5)}));
  ASSERT_GE(above, 0) << "marker above the centre not visible";
  ASSERT_GE(below, 0) << "marker below the centre not visible";
  EXPECT_LT(above, kH / 2.0);
  EXPECT_GT(below, kH / 2.0);
}

TEST_F(RenderTest, MarkersBeyondSceneCapacityAreDropped) {
  OffscreenRenderer r(model_, kW, kH, /*max_geoms=*/model_->ngeom + 2);
  std::vector<Marker> markers(10, RedSphere({18, 0, 0}, 1));
  r.Render(data_, SideCamera(), markers);
  EXPECT_GT(r.dropped_markers(), 0);
  OffscreenRenderer big(model_, kW, kH);
  big.Render(data_, SideCamera(), markers);
  EXPECT_EQ(big.dropped_markers(), 0);
}

TEST_F(RenderTest, NamedCamera) {
  OffscreenRenderer r(model_, kW, kH);
  CameraSpec cam;
  cam.name = "top";
  EXPECT_GT(r.Render(data_, cam).Variance(), 10.0);
  cam.name = "no_such_camera";
  EXPECT_THROW(r.Render(data_, cam), std::runtime_error);
}

TEST_F(RenderTest, OverlayTextChangesTheCorner) {
  OffscreenRenderer r(model_, kW, kH);
  const Image plain = r.Render(data_, SideCamera(-20));
  const Image text = r.Render(data_, SideCamera(-20), {}, "t = 1.25 s");
  long changed = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 120; ++x)
      for (int k = 0; k < 3; ++k) changed += Pixel(plain, x, y)[k] != Pixel(text, x, y)[k];
  EXPECT_GT(changed, 50);
}

TEST_F(RenderTest, SizeBeyondOffscreenBufferThrows) {
  const int w = model_->vis.global.offwidth + 1;
  try {
    OffscreenRenderer r(model_, w, kH);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("offscreen"), std::string::npos) << e.what();
  }
  EXPECT_THROW(OffscreenRenderer(model_, 0, kH), std::runtime_error);
}

TEST_F(RenderTest, SeveralContextsCoexist) {
  OffscreenRenderer a(model_, kW, kH);
  const Image first = a.Render(data_, SideCamera(-20));
  {
    OffscreenRenderer b(model_, 160, 120);
    const Image small = b.Render(data_, SideCamera(-20), {RedSphere({18, 0, 0}, 3)});
    EXPECT_EQ(small.width, 160);
    EXPECT_TRUE(Red(Pixel(small, 80, 60)));
  }
  const Image again = a.Render(data_, SideCamera(-20));
  EXPECT_EQ(first.rgb, again.rgb);
  OffscreenRenderer moved = std::move(a);
  EXPECT_EQ(moved.Render(data_, SideCamera(-20)).rgb, first.rgb);
}

// A figure: two orthographic-looking views of the straight snake at 16 px per unit on white
// (no floor), a marker hidden inside a link unless layered in front, a height-scaled side
// view, and rectangles and text drawn over.
TEST_F(RenderTest, FigureViewsLayersRectsAndText) {
  OffscreenRenderer r(model_, 640, 480);
  const double s = 16;  // pixels per unit
  FigureView top;
  top.left = 0, top.top = 0, top.width = 640, top.height = 240;
  top.center = Eigen::Vector3d(18, 0, 0);
  top.forward = Eigen::Vector3d(0, 0, -1);
  top.up = Eigen::Vector3d(0, 1, 0);
  top.half_height = 120 / s;
  top.depth = 2;
  FigureView side = top;
  side.top = 240;
  side.forward = Eigen::Vector3d(0, 1, 0);
  side.up = Eigen::Vector3d(0, 0, 1);
  side.z_scale = 200;
  Marker high = RedSphere({30, 0, 0.02}, 0.25);  // 0.02 above the snake: 64 px up at x200
  high.layer = 1;
  side.markers = {high};
  Figure fig;
  fig.views = {top, side};
  fig.rects.push_back({600, 440, 30, 30, {0, 1, 0, 1}});
  fig.texts.push_back({10, 250, "HELLO FIGURE", {0, 0, 0}, false});
  Marker inside = RedSphere({9, 0, 0}, 0.08);  // within a link (radius 0.12)
  const Image hidden = r.RenderFigure(data_, fig, {inside});
  inside.layer = 1;
  const Image shown = r.RenderFigure(data_, fig, {inside});
  ASSERT_EQ(shown.width, 640);
  ASSERT_EQ(shown.height, 480);

  auto white = [](const unsigned char* p) { return p[0] > 245 && p[1] > 245 && p[2] > 245; };
  EXPECT_TRUE(white(Pixel(shown, 30, 30)));    // no floor, no skybox: the background
  EXPECT_TRUE(white(Pixel(shown, 30, 420)));
  EXPECT_FALSE(white(Pixel(shown, 320, 120)));  // the snake in the top view
  EXPECT_FALSE(white(Pixel(shown, 330, 360)));  // and in the side view
  // the layered marker shows where it is (x = 9: 144 px left of the centre), in both views
  EXPECT_FALSE(Red(Pixel(hidden, 176, 120)));
  EXPECT_TRUE(Red(Pixel(shown, 176, 120)));
  EXPECT_TRUE(Red(Pixel(shown, 176, 360)));
  // the side view's own marker, its height scaled: 64 px above the snake's row
  long n = 0;
  double rows = 0;
  for (int y = 240; y < 480; ++y)
    for (int x = 496; x < 528; ++x)
      if (Red(Pixel(shown, x, y))) {
        rows += y;
        ++n;
      }
  ASSERT_GT(n, 10);
  EXPECT_NEAR(rows / n, 360 - 64, 4);
  for (int y = 0; y < 240; ++y) EXPECT_FALSE(Red(Pixel(shown, 512, y))) << "top view row " << y;
  // the rectangle and the text
  const unsigned char* g = Pixel(shown, 615, 455);
  EXPECT_TRUE(g[1] > 200 && g[0] < 60 && g[2] < 60);
  long dark = 0;
  for (int y = 250; y < 250 + r.TextHeight(); ++y)
    for (int x = 10; x < 10 + r.TextWidth("HELLO FIGURE"); ++x) dark += Pixel(shown, x, y)[0] < 100;
  EXPECT_GT(dark, 40);
  EXPECT_GT(r.TextWidth("HELLO FIGURE"), r.TextWidth("HELLO"));

  fig.views[1].top = 300;  // reaches past the bottom
  EXPECT_THROW(r.RenderFigure(data_, fig), std::runtime_error);
}

TEST_F(RenderTest, PngRoundTripIsExact) {
  TempDir dir;
  OffscreenRenderer r(model_, kW, kH);
  const Image img = r.Render(data_, SideCamera(-20), {RedSphere({18, 0, 0}, 2)});
  const std::string path = dir.path() + "/frame.png";
  WritePng(path, img);
  EXPECT_FALSE(Exists(path + ".tmp"));
  const Image back = ReadPng(path);
  EXPECT_EQ(back.width, img.width);
  EXPECT_EQ(back.height, img.height);
  EXPECT_EQ(back.rgb, img.rgb);

  Image noise;
  noise.width = 37;
  noise.height = 23;
  std::mt19937 rng(7);
  for (int i = 0; i < 3 * 37 * 23; ++i) noise.rgb.push_back(static_cast<unsigned char>(rng()));
  WritePng(path, noise);  // overwrites
  EXPECT_EQ(ReadPng(path).rgb, noise.rgb);
}

TEST(PngTest, UnwritablePathThrowsAndLeavesNothing) {
  Image img;
  img.width = 2;
  img.height = 2;
  img.rgb.assign(12, 200);
  const std::string missing_dir = "/tmp/hf_no_such_dir_for_render_test/x.png";
  try {
    WritePng(missing_dir, img);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(missing_dir + ":", 0), 0u) << e.what();
  }
  EXPECT_FALSE(Exists(missing_dir));
  EXPECT_FALSE(Exists(missing_dir + ".tmp"));

  // the final rename fails (the target is a non-empty directory): the .tmp file must go
  TempDir dir;
  const std::string target = dir.path() + "/is_a_dir";
  ASSERT_EQ(mkdir(target.c_str(), 0755), 0);
  std::ofstream(target + "/keep") << "x";
  EXPECT_THROW(WritePng(target, img), std::runtime_error);
  EXPECT_FALSE(Exists(target + ".tmp"));

  Image bad;
  bad.width = 3;
  bad.height = 3;
  bad.rgb.assign(5, 0);
  EXPECT_THROW(WritePng(dir.path() + "/bad.png", bad), std::runtime_error);
  EXPECT_FALSE(Exists(dir.path() + "/bad.png"));
}

TEST(PngTest, ReadErrorsNameTheFile) {
  const std::string path = "/tmp/hf_no_such_file_for_render_test.png";
  try {
    ReadPng(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST_F(RenderTest, EncodeMp4) {
  if (!FfmpegAvailable()) GTEST_SKIP() << "ffmpeg not on PATH";
  TempDir dir;
  OffscreenRenderer r(model_, 160, 120);
  for (int i = 0; i < 5; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "/frame_%05d.png", i);
    WritePng(dir.path() + name, r.Render(data_, SideCamera(-20 + 5 * i)));
  }
  const std::string out = dir.path() + "/out.mp4";
  ASSERT_TRUE(EncodeMp4(dir.path() + "/frame_%05d.png", 10, out));
  struct stat st;
  ASSERT_EQ(stat(out.c_str(), &st), 0);
  EXPECT_GT(st.st_size, 100);
  EXPECT_FALSE(Exists(out + ".tmp"));

  const std::string none = dir.path() + "/none.mp4";
  EXPECT_THROW(EncodeMp4(dir.path() + "/missing_%05d.png", 10, none), std::runtime_error);
  EXPECT_FALSE(Exists(none));
  EXPECT_FALSE(Exists(none + ".tmp"));
}

}  // namespace
}  // namespace hyperfit
