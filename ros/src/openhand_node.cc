// openhand_node on ijpf (docs/ros.md): roscpp services and topics over
// ijpf::scenarios::OpenHandNode, which holds the logic (scenarios/openhand.h). Nothing here but
// parameters in, messages out.
//
//   roslaunch openhand_node twin.launch      the Bullet twin, paced to the wall clock
//   roslaunch openhand_node hand.launch      the Model O on Dynamixel servos
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/openhand.h"
#include "openhand_node/HoldServos.h"
#include "openhand_node/MoveServos.h"
#include "openhand_node/OperatingMode.h"
#include "openhand_node/ReadCurrent.h"
#include "openhand_node/ReadLoad.h"
#include "openhand_node/ReadServos.h"
#include "openhand_node/ReadTemperature.h"
#include "openhand_node/RunExperiment.h"
#include "openhand_node/TorqueServos.h"

namespace {

using ijpf::scenarios::OpenHandNode;

constexpr const char* kCameraFrame = "palm_camera_optical";

class RosOutputs : public ijpf::scenarios::OpenHandOutputs {
 public:
  explicit RosOutputs(ros::NodeHandle& nh)
      : joints_(nh.advertise<sensor_msgs::JointState>("/joint_states", 50)),
        pom_(nh.advertise<geometry_msgs::PoseStamped>("/ijpf/pom", 50)),
        image_(nh.advertise<sensor_msgs::Image>("/ijpf/palm_camera/image_raw", 2)),
        info_(nh.advertise<sensor_msgs::CameraInfo>("/ijpf/palm_camera/camera_info", 2)) {}

  void joints(const std::vector<std::string>& names, const std::vector<double>& positions,
              const std::vector<double>& efforts) override {
    sensor_msgs::JointState m;
    m.header.stamp = ros::Time::now();
    m.name = names;
    m.position = positions;
    m.effort = efforts;
    joints_.publish(m);
  }
  void pom(const Eigen::Vector3d& p) override {
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = kCameraFrame;
    m.pose.position.x = p.x();
    m.pose.position.y = p.y();
    m.pose.position.z = p.z();
    m.pose.orientation.w = 1;  // the POM's position is what is tracked and controlled
    pom_.publish(m);
  }
  void image(const cv::Mat& bgr, const ijpf::hal::CameraIntrinsics& c) override {
    const ros::Time now = ros::Time::now();
    if (image_.getNumSubscribers() > 0 && bgr.type() == CV_8UC3) {
      sensor_msgs::Image m;
      m.header.stamp = now;
      m.header.frame_id = kCameraFrame;
      m.height = static_cast<std::uint32_t>(bgr.rows);
      m.width = static_cast<std::uint32_t>(bgr.cols);
      m.encoding = "bgr8";
      m.step = static_cast<std::uint32_t>(bgr.cols * 3);
      m.data.resize(static_cast<std::size_t>(m.step) * m.height);
      for (int r = 0; r < bgr.rows; ++r) std::memcpy(&m.data[r * m.step], bgr.ptr(r), m.step);
      image_.publish(m);
    }
    sensor_msgs::CameraInfo info;
    info.header.stamp = now;
    info.header.frame_id = kCameraFrame;
    info.width = static_cast<std::uint32_t>(c.width);
    info.height = static_cast<std::uint32_t>(c.height);
    info.distortion_model = "plumb_bob";
    info.D = c.distortion;
    info.D.resize(5, 0.0);
    info.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
    info_.publish(info);
  }

 private:
  ros::Publisher joints_, pom_, image_, info_;
};

template <typename T>
T required(ros::NodeHandle& pnh, const std::string& name) {
  T v;
  if (!pnh.getParam(name, v))
    throw std::invalid_argument("~" + name + ": missing or of the wrong type (see ros/param/*.yaml)");
  return v;
}

template <typename T>
T optional(ros::NodeHandle& pnh, const std::string& name, T fallback) {
  if (!pnh.hasParam(name)) return fallback;
  return required<T>(pnh, name);
}

}  // namespace

int main(int argc, char** argv) {
  // ijpf's stop signals (hal/stop.h) instead of roscpp's: the first SIGINT ends an experiment
  // through its normal exit (torque off, outputs written), then the node.
  ros::init(argc, argv, "OpenHandNode", ros::init_options::NoSigintHandler);
  ijpf::hal::install_stop_signals();
  ros::NodeHandle nh, pnh("~");
  std::unique_ptr<RosOutputs> outputs;
  std::unique_ptr<OpenHandNode> node;
  try {
    ijpf::scenarios::OpenHandParams p;
    p.openhand_type = required<std::string>(pnh, "openhand_type");
    p.servo_ids = required<std::vector<int>>(pnh, "servo_ids");
    p.servo_type = required<std::string>(pnh, "servo_type");
    p.motor_offset = required<std::vector<double>>(pnh, "motor_offset");
    p.abduction_limit = optional<double>(pnh, "abduction_limit", 1.0);
    ijpf::scenarios::OpenHandNodeOptions o;
    o.backend = required<std::string>(pnh, "backend");
    o.scenario = required<std::string>(pnh, "scenario");
    o.hardware = required<std::string>(pnh, "hardware");
    if (pnh.hasParam("seed")) {
      const int seed = required<int>(pnh, "seed");
      if (seed < 0) throw std::invalid_argument("~seed: must be >= 0");
      o.seed = static_cast<std::uint64_t>(seed);
    }
    if (o.backend == "dynamixel") {
      o.overrides.port = required<std::string>(pnh, "servo_port");
      // The hardware file's camera, unless given here (the twin server's stream, another device).
      if (pnh.hasParam("camera")) o.overrides.camera = required<std::string>(pnh, "camera");
      if (pnh.hasParam("calibration")) o.overrides.calibration = required<std::string>(pnh, "calibration");
      if (pnh.hasParam("baud")) o.overrides.baud = required<int>(pnh, "baud");
    }
    o.period_s = optional<double>(pnh, "period_s", o.period_s);
    o.camera_hz = optional<double>(pnh, "camera_hz", o.camera_hz);
    o.experiment_speed = optional<double>(pnh, "experiment_speed", o.experiment_speed);
    ROS_INFO("Initializing %s with servos [%d, %d, %d, %d], Dynamixel model %s, on the %s backend", p.openhand_type.c_str(),
             p.servo_ids.size() > 0 ? p.servo_ids[0] : -1, p.servo_ids.size() > 1 ? p.servo_ids[1] : -1,
             p.servo_ids.size() > 2 ? p.servo_ids[2] : -1, p.servo_ids.size() > 3 ? p.servo_ids[3] : -1,
             p.servo_type.c_str(), o.backend.c_str());
    outputs = std::make_unique<RosOutputs>(nh);
    node = std::make_unique<OpenHandNode>(o, p, outputs.get());
    node->start();
  } catch (const std::exception& e) {
    ROS_FATAL("openhand_node: %s", e.what());
    return 2;
  }

  auto answer = [](const OpenHandNode::Reply& r, const char*) {
    if (r.err) ROS_WARN("%s", r.message.c_str());
    return r.err;
  };
  std::vector<ros::ServiceServer> services;
  using namespace openhand_node;
  services.push_back(nh.advertiseService<MoveServos::Request, MoveServos::Response>(
      "/openhand_node/move_servos", [&](MoveServos::Request& q, MoveServos::Response& a) {
        a.err = answer(node->move_servos(q.pos), "move_servos");
        return true;
      }));
  services.push_back(nh.advertiseService<ReadServos::Request, ReadServos::Response>(
      "/openhand_node/read_servos", [&](ReadServos::Request&, ReadServos::Response& a) {
        const ijpf::scenarios::ServoReadings s = node->read_servos();
        a.pos = s.pos;
        a.enc = s.enc;
        a.ref = s.ref;
        return true;
      }));
  services.push_back(nh.advertiseService<TorqueServos::Request, TorqueServos::Response>(
      "/openhand_node/torque_servos", [&](TorqueServos::Request& q, TorqueServos::Response& a) {
        a.err = answer(node->torque_servos(q.servo_indices, q.torq), "torque_servos");
        return true;
      }));
  services.push_back(nh.advertiseService<OperatingMode::Request, OperatingMode::Response>(
      "/openhand_node/set_operating_mode", [&](OperatingMode::Request& q, OperatingMode::Response& a) {
        const std::vector<bool> modes(q.pos_control.begin(), q.pos_control.end());
        a.err = answer(node->set_operating_mode(modes, q.servo_indices), "set_operating_mode");
        return true;
      }));
  services.push_back(nh.advertiseService<HoldServos::Request, HoldServos::Response>(
      "/openhand_node/hold_servos", [&](HoldServos::Request& q, HoldServos::Response& a) {
        a.err = answer(node->hold_servos(q.offset_scale), "hold_servos");
        return true;
      }));
  services.push_back(nh.advertiseService<ReadLoad::Request, ReadLoad::Response>(
      "/openhand_node/read_load", [&](ReadLoad::Request&, ReadLoad::Response& a) {
        a.load = node->read_load();
        return true;
      }));
  services.push_back(nh.advertiseService<ReadCurrent::Request, ReadCurrent::Response>(
      "/openhand_node/read_current", [&](ReadCurrent::Request&, ReadCurrent::Response& a) {
        a.curr = node->read_current();
        return true;
      }));
  services.push_back(nh.advertiseService<ReadTemperature::Request, ReadTemperature::Response>(
      "/openhand_node/read_temperature", [&](ReadTemperature::Request&, ReadTemperature::Response& a) {
        a.temp = node->read_temperature();
        return true;
      }));
  services.push_back(nh.advertiseService<RunExperiment::Request, RunExperiment::Response>(
      "/ijpf/run_experiment", [&](RunExperiment::Request& q, RunExperiment::Response& a) {
        ijpf::scenarios::ExperimentRequest r;
        r.scenario = q.scenario;
        r.seed = q.seed;
        r.sets = q.set;
        for (const auto& pt : q.path) r.path_mm.emplace_back(pt.x, pt.y, pt.z);
        r.identify_only = q.identify_only;
        r.video = q.video;
        r.out = q.out;
        const ijpf::scenarios::ExperimentReply e = node->run_experiment(r);
        a.err = e.err;
        a.message = e.message;
        a.exit_code = e.exit_code;
        a.out = e.out;
        a.jinv_rows = static_cast<int>(e.jinv.rows());
        a.jinv_cols = static_cast<int>(e.jinv.cols());
        for (int i = 0; i < e.jinv.rows(); ++i)
          for (int j = 0; j < e.jinv.cols(); ++j) a.jinv.push_back(e.jinv(i, j));
        a.metrics_json = e.metrics.is_null() ? "" : e.metrics.dump();
        if (e.err) ROS_ERROR("run_experiment: %s", e.message.c_str());
        return true;
      }));
  ROS_INFO("openhand_node: services under /openhand_node/, /ijpf/run_experiment; topics /joint_states, /ijpf/pom, "
           "/ijpf/palm_camera/{image_raw,camera_info}");

  ros::AsyncSpinner spinner(4);  // an experiment holds one thread; the others answer meanwhile
  spinner.start();
  while (ros::ok() && !ijpf::hal::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  spinner.stop();
  node->stop();  // torque off
  ros::shutdown();
  return 0;
}
