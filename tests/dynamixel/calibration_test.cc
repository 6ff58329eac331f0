// Camera intrinsics from the files OpenCV's calibration tools write.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>

#include "ijpf/hal/camera.h"

namespace ijpf::hal {
namespace {

class Calibration : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ijpf_calib_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

const cv::Mat kK = (cv::Mat_<double>(3, 3) << 612.5, 0, 321.25, 0, 611.0, 238.75, 0, 0, 1);
const cv::Mat kD = (cv::Mat_<double>(1, 5) << 0.11, -0.23, 0.001, -0.002, 0.05);

TEST_F(Calibration, TheSampleLayout) {
  {
    cv::FileStorage fs(file("c.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 1280 << "image_height" << 720 << "camera_matrix" << kK << "distortion_coefficients" << kD;
  }
  const CameraIntrinsics c = load_calibration(file("c.yaml"));
  EXPECT_EQ(c.width, 1280);
  EXPECT_EQ(c.height, 720);
  EXPECT_DOUBLE_EQ(c.fx, 612.5);
  EXPECT_DOUBLE_EQ(c.fy, 611.0);
  EXPECT_DOUBLE_EQ(c.cx, 321.25);
  EXPECT_DOUBLE_EQ(c.cy, 238.75);
  ASSERT_EQ(c.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c.distortion[1], -0.23);
}

TEST_F(Calibration, TheInteractiveCalibrationLayout) {
  {
    cv::FileStorage fs(file("c.xml"), cv::FileStorage::WRITE);
    fs << "cameraResolution" << std::vector<int>{640, 480} << "cameraMatrix" << kK << "dist_coeffs" << kD;
  }
  const CameraIntrinsics c = load_calibration(file("c.xml"));
  EXPECT_EQ(c.width, 640);
  EXPECT_DOUBLE_EQ(c.fx, 612.5);
  EXPECT_EQ(c.distortion.size(), 5u);
}

TEST_F(Calibration, TheShippedNominalFileIsTheTwinsPinhole) {
  const CameraIntrinsics c = load_calibration(std::string(IJPF_SOURCE_DIR) + "/hal/config/c920_640x480_nominal.yaml");
  const CameraIntrinsics twin;  // the renderer's default camera
  EXPECT_EQ(c.width, twin.width);
  EXPECT_EQ(c.height, twin.height);
  EXPECT_DOUBLE_EQ(c.fx, twin.fx);
  EXPECT_DOUBLE_EQ(c.cx, twin.cx);
  EXPECT_DOUBLE_EQ(c.cy, twin.cy);
}

TEST_F(Calibration, ErrorsNameTheFileAndTheEntry) {
  auto message = [&](const std::string& path) {
    try {
      load_calibration(path);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(file("none.yaml")), file("none.yaml") + ": no such calibration file");
  {
    cv::FileStorage fs(file("a.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480 << "distortion_coefficients" << kD;
  }
  EXPECT_EQ(message(file("a.yaml")), file("a.yaml") + ": camera_matrix: missing");
  {
    cv::FileStorage fs(file("b.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << cv::Mat::eye(2, 2, CV_64F)
       << "distortion_coefficients" << kD;
  }
  EXPECT_EQ(message(file("b.yaml")), file("b.yaml") + ": camera_matrix: expected 3 x 3");
  std::ofstream(file("junk.yaml")) << "this: [is not: {an opencv file\n";
  EXPECT_EQ(message(file("junk.yaml")).rfind(file("junk.yaml") + ": ", 0), 0u);
  // Matrices are read value by value, their declared size checked first: OpenCV's own reader
  // allocated the 8 GB an n-dimensional matrix of 10^9 values declares.
  const std::string head = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n";
  const std::string k = "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 494., 0., 319.5, 0., 494., 239.5, 0., 0., 1. ]\n";
  std::ofstream(file("nd.yaml")) << head << k
                                 << "distortion_coefficients: !!opencv-nd-matrix\n   sizes: [ 1000000000 ]\n   dt: d\n   data: [ 0., 0. ]\n";
  EXPECT_EQ(message(file("nd.yaml")), file("nd.yaml") + ": distortion_coefficients: expected a 2-D matrix (rows, cols, dt, data)");
  std::ofstream(file("big.yaml")) << head << k
                                  << "distortion_coefficients: !!opencv-matrix\n   rows: 100000\n   cols: 100000\n   dt: d\n   data: [ 0. ]\n";
  EXPECT_EQ(message(file("big.yaml")),
            file("big.yaml") + ": distortion_coefficients: a matrix of 100000 x 100000; expected 3 x 3, or up to 14 coefficients");
  std::ofstream(file("short.yaml")) << head << k
                                    << "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0. ]\n";
  EXPECT_EQ(message(file("short.yaml")), file("short.yaml") + ": distortion_coefficients: data: 2 values for a 1 x 5 matrix");
  // OpenCV 4.6's YAML reader never returns on this (found by fuzz_calibration); yaml-cpp refuses
  // it first.
  std::ofstream(file("loop.yaml")) << "%YAML:1.0\n a:]\nncv-\n";
  EXPECT_EQ(message(file("loop.yaml")).rfind(file("loop.yaml") + ": not an OpenCV calibration file (YAML: ", 0), 0u)
      << message(file("loop.yaml"));
  std::ofstream(file("square.yaml")) << head << k
                                     << "distortion_coefficients: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n";
  EXPECT_EQ(message(file("square.yaml")),
            file("square.yaml") + ": distortion_coefficients: a 2 x 2 matrix; expected a row or a column of coefficients");
  std::ofstream(file("text.yaml")) << head << k
                                   << "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., zero, 0. ]\n";
  EXPECT_EQ(message(file("text.yaml")), file("text.yaml") + ": distortion_coefficients: data: value 3 is not a number");
  // Garbage OpenCV chokes on: its message, which runs over lines, comes back on one.
  for (const char* garbage : {"%YAML:1.0\n{{{{ not: [ calibration\n", "<?xml version=\"1.0\"?>\n<opencv_storage><x>\n",
                              "\x01\x02\xff\xfe binary"}) {
    std::ofstream(file("garbage.yaml")) << garbage;
    const std::string m = message(file("garbage.yaml"));
    EXPECT_EQ(m.rfind(file("garbage.yaml") + ": ", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace ijpf::hal
