// Tests of hyperfit_render: offscreen rendering, markers, PNG files, plots and MP4s.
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
#include "hyperfit/render/plot.h"
#include "hyperfit/render/renderer.h"
#include "hyperfit/render/video.h"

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

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/hf_render_test_XXXXXX";
    if (!mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() { std::system(("rm -rf '" + path_ + "'").c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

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
    PlotSpec spec;
    spec.width = 200;
    spec.height = 150;
    RenderPlot(spec, {});
  }
  const Image again = a.Render(data_, SideCamera(-20));
  EXPECT_EQ(first.rgb, again.rgb);
  OffscreenRenderer moved = std::move(a);
  EXPECT_EQ(moved.Render(data_, SideCamera(-20)).rgb, first.rgb);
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

int CountColour(const Image& img, int r, int g, int b) {
  int n = 0;
  for (size_t i = 0; i + 2 < img.rgb.size(); i += 3)
    n += std::abs(img.rgb[i] - r) < 60 && std::abs(img.rgb[i + 1] - g) < 60 &&
         std::abs(img.rgb[i + 2] - b) < 60;
  return n;
}

TEST(PlotTest, TwoSeriesPlotIsNonBlankWithRequestedSize) {
  PlotSeries a{"sin", {}, {}, {1, 0, 0}}, b{"decay", {}, {}, {0, 0, 1}};
  for (int i = 0; i < 5000; ++i) {  // more than mjMAXLINEPNT points: downsampled
    const double t = i * 0.002;
    a.x.push_back(t);
    a.y.push_back(std::sin(t * 3));
    b.x.push_back(t);
    b.y.push_back(std::exp(-t));
  }
  PlotSpec spec;
  spec.title = "tracking error";
  spec.xlabel = "time [s]";
  spec.ylabel = "error [m]";
  spec.width = 640;
  spec.height = 360;
  const Image img = RenderPlot(spec, {a, b});
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 360);
  EXPECT_EQ(img.rgb.size(), 3u * 640 * 360);
  EXPECT_GT(img.Variance(), 100.0);
  EXPECT_GT(CountColour(img, 255, 0, 0), 200);  // the red line
  EXPECT_GT(CountColour(img, 0, 0, 255), 200);  // the blue line

  spec.log_y = true;
  const Image log_img = RenderPlot(spec, {a, b});  // sin < 0 is clamped to 1e-12
  EXPECT_GT(log_img.Variance(), 100.0);
  EXPECT_NE(log_img.rgb, img.rgb);
}

TEST(PlotTest, BadInputThrows) {
  PlotSeries bad{"bad", {1, 2, 3}, {1, 2}, {0, 0, 1}};
  EXPECT_THROW(RenderPlot(PlotSpec{}, {bad}), std::runtime_error);
  PlotSpec zero;
  zero.width = 0;
  EXPECT_THROW(RenderPlot(zero, {}), std::runtime_error);
  EXPECT_THROW(RenderPlot(PlotSpec{}, std::vector<PlotSeries>(mjMAXLINE + 1)), std::runtime_error);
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
