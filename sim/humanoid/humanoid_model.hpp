#pragma once
// A humanoid from its description (description.hpp) in ODE: one body per link, a hinge per leg
// joint with the description's stops, position-PD servos with the description's torque limits
// run every physics tick (1 kHz by default), box collision against the ground plane z = 0, and
// the sensors README.md lists: ankle force/torque, the ZMP from them, a torso IMU, poses.
//
// Deterministic: ODE's exact solver (dWorldStep), contacts in a fixed order, no shared space, so
// a model replays bit for bit; each model owns its world, so models on separate threads give
// their serial results. One model must not be used by two threads at once.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/humanoid/description.hpp"

namespace gaitlab::sim {

struct ServoGains {
  double kp = 0.0;  // N m / rad
  double kd = 0.0;  // N m s / rad
};

struct HumanoidConfig {
  double dt = 0.001;  // s: one physics tick and one servo update
  // Per leg joint (hip yaw ... ankle roll), both legs alike: HUBO's. Stiff, as its harmonic-drive
  // servos are: with a third of these kp the torso pitched 3-5 deg in 15 cm steps, against the
  // seed's < 2. The servo is explicit, so kd dt must stay well below the inertia the joint moves
  // when the foot is in the air: about 0.0065 kg m^2 for the ankle roll, where kd 14 (kd dt / I =
  // 2.2) made a lifted foot chatter at the servos' 150 N m, and 3x kd on the hip yaw set it
  // spinning. A robot with much lighter links than HUBO's needs softer gains.
  std::array<ServoGains, kLegJoints> gains{{{1500, 15}, {9000, 52}, {9000, 52}, {9000, 52}, {4500, 8}, {4500, 8}}};
  double friction = 1.0;            // Coulomb coefficient, foot on ground
  double contact_stiffness = 2e5;   // N/m per contact point
  double contact_damping = 2e3;     // N s/m per contact point
};

// The wrench the foot exerts on the leg at the ankle centre (where the sensor is), world frame:
// standing still, force.z() is about the weight that foot carries.
struct AnkleWrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
};

struct ImuReading {
  double roll = 0.0, pitch = 0.0, yaw = 0.0;                     // torso, Z-Y-X Euler angles
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();     // torso frame
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();         // specific force, torso frame (+z up when at rest)
};

using JointVector = std::array<double, kHumanoidJoints>;

class HumanoidModel {
 public:
  explicit HumanoidModel(const HumanoidDescription& description, const HumanoidConfig& config = {});
  ~HumanoidModel();
  HumanoidModel(const HumanoidModel&) = delete;
  HumanoidModel& operator=(const HumanoidModel&) = delete;

  // The robot at rest with joint angles q (servo targets too), torso upright at (x, y), lowered
  // until the lowest sole corner is `clearance` above the ground. Time restarts at 0.
  void reset(const JointVector& q = {}, double x = 0.0, double y = 0.0, double clearance = 0.001);
  // Servo targets for the next ticks; each is clamped to its joint's limits.
  void set_targets(const JointVector& q);
  // Adds a force at the torso's centre of mass during the next tick only (a push is several).
  void push_torso(const Eigen::Vector3d& force);
  // One physics tick: servo torques, contacts, dWorldStep, sensors.
  void step();

  double time() const { return static_cast<double>(ticks_) * config_.dt; }  // s since reset
  const HumanoidConfig& config() const { return config_; }
  const HumanoidDescription& description() const { return description_; }

  JointVector joint_angles() const;
  JointVector joint_rates() const;
  JointVector joint_torques() const { return torques_; }  // the servos' last commands
  AnkleWrench ankle_wrench(int side) const { return ankle_[static_cast<size_t>(side)]; }
  // The ZMP on the ground from the two ankle sensors and the feet's weight (so it assumes the
  // feet rest on the ground, as support feet do; a foot carrying under 1 % of the robot's weight
  // is left out); none when no foot carries weight.
  std::optional<Eigen::Vector2d> zmp() const;
  // The centre of pressure of the ground contacts themselves (ODE's contact forces): what the
  // sensors' ZMP estimates, for checking it.
  std::optional<Eigen::Vector2d> contact_cop() const { return contact_cop_; }
  double ground_force_z() const { return ground_force_z_; }  // N, sum over contacts
  ImuReading imu() const { return imu_; }
  Eigen::Isometry3d torso_pose() const;
  Eigen::Vector3d torso_velocity() const;  // of the torso's centre of mass, world frame
  Eigen::Isometry3d link_pose(int side, int joint) const;  // a leg link's frame in the world
  Eigen::Isometry3d sole_pose(int side) const;              // centre of the foot box's bottom face
  Eigen::Vector3d center_of_mass() const;
  Eigen::Vector3d center_of_mass_velocity() const;
  bool foot_contact(int side) const { return foot_contact_[static_cast<size_t>(side)]; }
  bool torso_contact() const { return torso_contact_; }  // a fall
  double mass() const { return description_.total_mass(); }

 private:
  struct Ode;
  void build();
  void collide();
  void read_sensors();
  // One value per leg joint, read from its hinge.
  template <typename Read>
  JointVector per_hinge(Read read) const;

  HumanoidDescription description_;
  HumanoidConfig config_;
  std::unique_ptr<Ode> ode_;
  JointVector targets_{};
  JointVector torques_{};
  std::array<AnkleWrench, kLegs> ankle_{};
  std::optional<Eigen::Vector2d> contact_cop_;
  double ground_force_z_ = 0.0;
  ImuReading imu_;
  Eigen::Vector3d last_torso_velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d pending_push_ = Eigen::Vector3d::Zero();
  std::array<bool, kLegs> foot_contact_{};
  bool torso_contact_ = false;
  int64_t ticks_ = 0;
};

}  // namespace gaitlab::sim
