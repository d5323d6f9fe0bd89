#include "plant/mujoco_engine.hpp"

#include <mujoco/mujoco.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "plant/differential_drive_mjcf.hpp"  // generated: kDifferentialDriveMjcf

namespace cdnc {
namespace {

constexpr const char* kModelName = "differential_drive.xml";

//! The shortest text that reads back as the same double, with '.' whatever the locale.
std::string number(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

//! The template with each {name} replaced by values.at(name); an unknown name is a bug here.
std::string fill(std::string_view text, const std::map<std::string, std::string, std::less<>>& values) {
  std::string out;
  out.reserve(text.size() + 512);
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find('{', at);
    if (open == std::string_view::npos) break;
    const std::size_t close = text.find('}', open);
    if (close == std::string_view::npos) throw std::logic_error("MJCF template: unclosed '{'");
    const auto value = values.find(text.substr(open + 1, close - open - 1));
    if (value == values.end()) {
      throw std::logic_error("MJCF template: unknown placeholder " +
                             std::string(text.substr(open, close - open + 1)));
    }
    out.append(text.substr(at, open - at)).append(value->second);
    at = close + 1;
  }
  out.append(text.substr(at));
  return out;
}

// MuJoCo reports a diverged simulation by counting a warning in mjData, printing it and
// appending it to MUJOCO_LOG.TXT in the working directory, then resetting the robot to its
// initial pose. The core writes no files: a handler keeps the text for the exception step()
// throws (only when no one else has installed one).
thread_local std::string last_warning;

void keep_warning(const char* message) noexcept {
  try {
    last_warning = message;
  } catch (...) {
  }
}

void install_warning_handler() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (mju_user_warning == nullptr) mju_user_warning = keep_warning;
  });
}

//! Yaw of the free joint's quaternion (w, x, y, z): the heading of the chassis's x axis.
double yaw_of(const mjtNum* q) {
  return std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
}

}  // namespace

struct MujocoEngine::Impl {
  mjModel* model = nullptr;
  mjData* data = nullptr;
  double timestep = 0;
  double max_wheel_speed = 0;
  int right_dof = 0, left_dof = 0;  // qvel index of each hinge
  long long steps = 0;
  double raw_yaw = 0;  // yaw_of at the last step, in (−π, π]
  double theta = 0;    // unwrapped

  ~Impl() {
    if (data != nullptr) mj_deleteData(data);
    if (model != nullptr) mj_deleteModel(model);
  }
};

std::string MujocoEngine::model_xml(const RobotParams& robot, const MujocoParams& settings,
                                    const Pose& pose) {
  const double r = robot.wheel_radius, half_track = robot.track_width / 2, m_w = settings.wheel_mass;
  const double chassis_mass = robot.mass - 2 * m_w;
  // Each wheel a thin disc: about its axle m r²/2, about a diameter m r²/4; its yaw inertia
  // about the robot's centre adds m (L/2)² (parallel axes).
  const double wheel_spin = m_w * r * r / 2, wheel_diametral = m_w * r * r / 4;
  const double chassis_inertia = robot.inertia - 2 * (wheel_diametral + m_w * half_track * half_track);
  if (!(chassis_mass > 0)) {
    throw std::invalid_argument("plant.mujoco.wheel_mass: two wheels of " + number(m_w) +
                                " kg leave no mass to the chassis of a " + number(robot.mass) +
                                " kg robot (2·wheel_mass must be < mass)");
  }
  if (!(chassis_inertia > 0)) {
    throw std::invalid_argument("plant.mujoco.wheel_mass: two wheels of " + number(m_w) + " kg at ±" +
                                number(half_track) + " m have a yaw inertia of " +
                                number(robot.inertia - chassis_inertia) +
                                " kg·m², not less than the whole robot's " + number(robot.inertia) +
                                " kg·m² (must be less)");
  }
  if (!(settings.timestep > 0) || !std::isfinite(settings.timestep)) {
    throw std::invalid_argument("plant.mujoco.timestep: " + number(settings.timestep) + " s (must be > 0)");
  }
  if (!(settings.friction >= 0) || !std::isfinite(settings.friction)) {
    throw std::invalid_argument("plant.mujoco.friction: " + number(settings.friction) + " (must be ≥ 0)");
  }
  const double caster_radius = r / 2, caster_gap = r / 100;
  return fill(kDifferentialDriveMjcf,
              {{"timestep", number(settings.timestep)},
               {"integrator", settings.integrator == MujocoIntegrator::rk4 ? "RK4" : "Euler"},
               {"friction", number(settings.friction)},
               {"x", number(pose.x)},
               {"y", number(pose.y)},
               {"z", number(r)},
               {"qw", number(std::cos(pose.theta / 2))},
               {"qz", number(std::sin(pose.theta / 2))},
               {"chassis_mass", number(chassis_mass)},
               {"chassis_inertia", number(chassis_inertia)},
               {"wheel_mass", number(m_w)},
               {"wheel_radius", number(r)},
               {"wheel_spin", number(wheel_spin)},
               {"wheel_diametral", number(wheel_diametral)},
               {"half_track", number(half_track)},
               {"caster_x", number(half_track)},
               {"caster_z", number(caster_radius - r + caster_gap)},
               {"caster_radius", number(caster_radius)}});
}

MujocoEngine::MujocoEngine(const RobotParams& robot, const MujocoParams& settings, const Pose& pose)
    : impl_(std::make_unique<Impl>()) {
  install_warning_handler();
  const std::string xml = model_xml(robot, settings, pose);

  // From memory: a virtual file system holding the one file (mjVFS is a couple of MB: heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kModelName, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("MuJoCo: could not make the model's virtual file");
  }
  const int file = mj_findFileVFS(vfs.get(), kModelName);
  std::memcpy(vfs->filedata[file], xml.data(), xml.size());
  char error[1024] = "";
  impl_->model = mj_loadXML(kModelName, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (impl_->model == nullptr) throw std::runtime_error(std::string("MuJoCo: ") + error);
  impl_->data = mj_makeData(impl_->model);
  if (impl_->data == nullptr) throw std::runtime_error("MuJoCo: could not allocate the model's data");

  const mjModel* m = impl_->model;
  impl_->right_dof = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "right")];
  impl_->left_dof = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, "left")];
  impl_->timestep = settings.timestep;
  impl_->max_wheel_speed = robot.max_wheel_speed;
  impl_->raw_yaw = yaw_of(impl_->data->qpos + 3);
  impl_->theta = pose.theta;
}

MujocoEngine::~MujocoEngine() = default;
MujocoEngine::MujocoEngine(MujocoEngine&&) noexcept = default;
MujocoEngine& MujocoEngine::operator=(MujocoEngine&&) noexcept = default;

void MujocoEngine::step(Torques applied) {
  Impl& e = *impl_;
  if (!std::isfinite(applied.right) || !std::isfinite(applied.left)) {
    throw std::invalid_argument("MujocoEngine::step: a torque is not finite");
  }
  // A motor at its no-load speed: no torque that would turn the wheel faster still.
  auto delivered = [&](double torque, int dof) {
    const double speed = e.data->qvel[dof];
    if ((torque > 0 && speed >= e.max_wheel_speed) || (torque < 0 && speed <= -e.max_wheel_speed)) return 0.0;
    return torque;
  };
  e.data->ctrl[0] = delivered(applied.right, e.right_dof);
  e.data->ctrl[1] = delivered(applied.left, e.left_dof);
  if (!last_warning.empty()) last_warning.clear();  // only this step's text in the message
  mj_step(e.model, e.data);
  for (const int warning : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC, mjWARN_BADCTRL}) {
    if (e.data->warning[warning].number > 0) {
      throw std::runtime_error("MuJoCo: the simulation diverged at t = " + number(time()) + " s" +
                               (last_warning.empty() ? std::string() : ": " + last_warning));
    }
  }
  ++e.steps;
  const double raw = yaw_of(e.data->qpos + 3);
  e.theta += std::remainder(raw - e.raw_yaw, 2 * std::numbers::pi);
  e.raw_yaw = raw;
}

RobotState MujocoEngine::state() const {
  const mjtNum* q = impl_->data->qpos;
  const mjtNum* qd = impl_->data->qvel;
  const double w = q[3], x = q[4], y = q[5], z = q[6];
  // The chassis's x axis in the world (first column of the rotation matrix) and the world z
  // component of its angular velocity (a free joint's angular velocity is in the body frame).
  const double forward[3] = {1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)};
  const double up[3] = {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
  RobotState s;
  s.x = q[0];
  s.y = q[1];
  s.theta = impl_->theta;
  s.v = qd[0] * forward[0] + qd[1] * forward[1] + qd[2] * forward[2];
  s.omega = qd[3] * up[0] + qd[4] * up[1] + qd[5] * up[2];
  return s;
}

double MujocoEngine::time() const { return static_cast<double>(impl_->steps) * impl_->timestep; }

WheelSpeeds MujocoEngine::wheel_speeds() const {
  return {impl_->data->qvel[impl_->right_dof], impl_->data->qvel[impl_->left_dof]};
}

}  // namespace cdnc
