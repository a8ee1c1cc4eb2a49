#pragma once
// The BRAT in ODE (docs/brat.md): a free-standing torso on two legs of hip, knee and ankle pitch
// servos, standing on a ground plane; it can fall. Each servo is an HS-645 at 4.8 V: a position
// controller whose hinge speed is limited to 4.36 rad/s and whose torque to 0.755 N*m. Dimensions and
// masses are documented where they are defined (brat_model.cpp), with their source or estimate.
//
// Threads: each model owns its ODE world, threading implementation and geoms (no shared space);
// reset() and step() set up ODE's per-thread data for the calling thread on first use. Separate
// models may step on separate threads; one model must not be used by two threads at once.
// Determinism: dWorldStep (not QuickStep) and a seeded std::mt19937_64 for the noise, so the same
// seed and the same targets give a bit-identical trajectory.
//
// Joint order is the protocol's: 0 L hip, 1 L knee, 2 L ankle, 3 R hip, 4 R knee, 5 R ankle.
// Angles in radians, 0 = standing straight; hip and ankle positive pitch the leg forward, knee
// positive bends it. The world: +x forward, +z up, gravity -9.81 m/s^2, left leg on +y.
// In detail: a positive hip swings the thigh forward, a positive knee swings the shank back, a
// positive ankle lifts the toe; (a, 2a, a) on both legs is a crouch with the feet flat. The same
// signs on both legs (the right leg's mirrored wiring is the channel map's job, docs/brat.md).
// Torso: 0.10 m wide; its centre stands at standing_height_m() = 0.16 m; total mass 0.69 kg.
#include <array>
#include <cstdint>
#include <memory>

namespace gaitlab::sim {

struct BratConfig {
  double dt_s = 0.002;              // physics step
  double servo_speed_rad_s = 4.36;  // HS-645 at 4.8 V: 60 degrees in 0.24 s
  double servo_torque_nm = 0.755;   // HS-645 at 4.8 V: 7.7 kg*cm
  double friction = 0.8;            // foot-ground Coulomb coefficient (rubber-ish feet on a floor)
  double accel_noise_g = 0.004;     // MPU6050 accelerometer noise, 1 sigma per axis (datasheet: 400 ug/sqrt(Hz))
};

// What no sensor on the real robot measures (docs/brat.md "Ground truth").
struct BratTruth {
  double sim_time_s = 0.0;
  double x = 0.0, y = 0.0, z = 0.0;           // torso centre, m
  double roll = 0.0, pitch = 0.0, yaw = 0.0;  // torso attitude, rad (ZYX)
  double distance = 0.0;                      // forward (+x) travel of the torso since reset, m
  bool fallen = false;                        // tilt > 60 degrees or torso below 40 % of standing height
};

class BratModel {
 public:
  explicit BratModel(const BratConfig& config = {}, uint64_t seed = 1);
  ~BratModel();
  BratModel(const BratModel&) = delete;
  BratModel& operator=(const BratModel&) = delete;

  // Standing straight on flat ground, at rest, servo targets 0; seed drives the sensor noise.
  void reset(uint64_t seed);
  // Servo targets, each clamped to the model's mechanical range of +-90 degrees.
  void set_targets(const std::array<double, 6>& target_rad);
  void step();  // one physics step of config.dt_s
  double dt_s() const;
  double time_s() const;

  std::array<double, 6> joint_angles() const;
  std::array<double, 6> targets() const;
  // Specific force at the MPU6050 (torso centre) in the sensor's axes (+x forward, +z up when
  // level), in g, noise included: about (0, 0, +1) standing still and level.
  std::array<double, 3> accel_g();
  // Angular rate of the torso in the sensor's axes, deg/s (the MPU6050's gyro registers).
  std::array<double, 3> gyro_dps() const;
  BratTruth truth() const;

  // Pulse width (us) <-> servo angle: 1500 us = 0 rad, +-1000 us = +-90 degrees.
  static double pulse_to_rad(double pulse_us);
  static double rad_to_pulse(double rad);
  // Height of the torso centre above the ground when standing straight, m.
  static double standing_height_m();

 private:
  struct Ode;
  BratConfig config_;
  std::unique_ptr<Ode> ode_;
};

}  // namespace gaitlab::sim
