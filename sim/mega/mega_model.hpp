#pragma once
// ODE model of the seed-002 Mega biped: a 90 x 90 x 45 mm body hanging from a ball joint above it,
// two legs of hip / knee / ankle pitch hinges, each driven by a 28BYJ-48, the soles just above two
// free discs that slide on the ground. Dimensions, masses and their sources: sim/mega/README.md.
//
// Frames. World: x forward, y left, z up, ground plane z = 0. The body frame equals the world frame
// when the robot stands level. The ADXL345 sits at the body's centre with its +X axis up (body +z),
// +Y to the robot's right (body -y) and +Z forward (body +x), a right-handed triad that matches the
// seed's Table I (x reads about +1 g at rest).
//
// Joint angles: a positive step count turns the child link about the +y (left) axis by the right-hand
// rule, so positive hip steps swing the leg backward. Zero steps = straight legs, feet flat.
#include <cstdint>
#include <memory>

#include "sim/mega/adxl345_model.hpp"
#include "sim/mega/push_schedule.hpp"
#include "sim/mega/stepper_28byj48.hpp"

namespace gaitlab::sim {

struct MegaParams {
  // Integration (STYLE.md, ODE notes): QuickStep, ERP/CFM in the usual band, real gravity.
  double dt_s = 0.001;            // 1 ms keeps the 15 g feet stable on stiff contacts
  int quickstep_iterations = 30;
  // dWorldStep (dense LCP): with QuickStep (30 iterations) the stiff hinge motors on 15 g feet and
  // the foot-disc contacts did not converge and the body rocked by several degrees at rest. Nine
  // bodies cost ~50 us per step, still 20x real time.
  bool exact_solver = true;
  double erp = 0.2;
  double cfm = 1e-5;
  double gravity_mps2 = 9.81;
  double settle_s = 0.5;  // run before time zero, twice: damped, then undamped (see settle())

  // Geometry (m) and masses (kg): estimates, see README.md.
  double body_size_m[3] = {0.090, 0.090, 0.045};  // x (depth), y (width), z (height): the seed
  double body_mass_kg = 0.18;    // cardboard box, breadboard + ADXL345 + LEDs, wiring, both hip motors
  double hip_offset_y_m = 0.025; // lateral distance of each hip from the centre line
  double hip_below_body_m = 0.005;
  double upper_leg_m = 0.055;    // hip axis to knee axis
  double lower_leg_m = 0.055;    // knee axis to ankle axis
  double upper_leg_mass_kg = 0.045;  // 10 g PLA + the knee's 28BYJ-48 (~35 g)
  double lower_leg_mass_kg = 0.045;  // 10 g PLA + the ankle's 28BYJ-48
  double foot_size_m[3] = {0.070, 0.035, 0.008};
  double foot_forward_m = 0.010;     // foot centre ahead of the ankle axis
  double ankle_above_foot_m = 0.005; // ankle axis above the foot's top face
  double foot_mass_kg = 0.015;
  double disc_radius_m = 0.045;
  double disc_offset_y_m = 0.047;   // disc centres: 4 mm apart at the rims, each foot on the inner half
  double foot_clearance_m = 0.001;  // soles above the discs as built: the support carries the robot
  double disc_height_m = 0.008;
  double disc_mass_kg = 0.040;

  // Contacts.
  double mu_disc_ground = 0.05;  // the discs slide freely
  double mu_foot_disc = 1.5;     // the feet do not slip on their discs
  double mu_foot_ground = 0.8;
  double contact_soft_cfm = 1e-3;  // PLA on a disc is not rigid; stiffer contacts make the hanging body jitter
  double contact_soft_erp = 0.2;
  double surface_layer_m = 0.001;

  // Actuators (28BYJ-48 through ULN2003A). Their timing is the coils' (drive_coils): no rate here.
  double torque_moving_nm = 0.034;  // rated output torque while stepping (SPEC.md section 6)
  double torque_holding_nm = 0.50;  // energised and idle: the 64:1 gearbox self-locks (README.md)
  double torque_detent_nm = 0.25;   // coils off: back-driving the gearbox takes this much (README.md)
  double servo_gain_per_s = 300.0;  // hinge follows the rotor: rad/s of correction per rad of error

  Adxl345Params accel{};
  // Pushes on the body's centre along its heading (push_schedule.hpp): off unless a world turns them on
  // (gaitlab-emu --pushes, hostd --pushes: sim/emu/emulator.hpp).
  MegaPushParams pushes{};
};

struct JointLimit {
  int16_t min_steps;
  int16_t max_steps;
};

class MegaModel {
 public:
  static constexpr int kJoints = 6;  // order: L hip, L knee, L ankle, R hip, R knee, R ankle
  // Soft limits in full steps (2048/turn): hip +/-70 deg, knee +/-70 deg, ankle +/-45 deg. The
  // firmware clamps commands to these and CAPABILITIES reports them.
  static constexpr JointLimit kJointLimits[kJoints] = {
      {-400, 400}, {-400, 400}, {-256, 256}, {-400, 400}, {-400, 400}, {-256, 256}};
  static const char* joint_name(int i);

  explicit MegaModel(const MegaParams& params = {}, uint64_t seed = 1);
  ~MegaModel();
  MegaModel(const MegaModel&) = delete;
  MegaModel& operator=(const MegaModel&) = delete;

  // The motors move only as their coils are driven, by the firmware's own StepperBank: ticked in
  // simulated time by the emulator (sim/emu/sim_hal.hpp), or on simavr's pins (sim/avr).
  // Joint i's ULN2003A inputs IN1..IN4 (bit 0 = IN1; 0 = released), applied from the next step on.
  // False for a pattern that is not a half step (the rotor keeps its position).
  bool drive_coils(int i, uint8_t pattern);
  // Hardware in the loop: joint i's rotor is at `half_steps` (4096 per turn) with its coils on or
  // off, as sim/avr decoded it from the firmware's pins. `moving`: the firmware is stepping it, so
  // the motor has its moving torque, not its holding one.
  void set_coil_state(int i, int32_t half_steps, bool energised, bool moving = false);
  void release();  // every coil off

  void step();  // one physics step of dt()
  double dt() const { return params_.dt_s; }
  double time_s() const { return static_cast<double>(steps_) * params_.dt_s; }
  uint64_t step_count() const { return steps_; }

  // Ground truth: where joint i's rotor is, in half-steps from the pose the model was built in.
  int32_t rotor_half_steps(int i) const;
  // Sensor registers of sample `sample_index` (the harness numbers samples by its own clock).
  void accel_raw_at(int16_t out[3], uint64_t sample_index) const { accel_.read_raw(out, sample_index); }
  bool energised() const;

  void accel_raw(int16_t out[3]);      // ADXL345 LSBs with noise
  void accel_g(double out[3]) const;   // filtered, noiseless
  double joint_angle_rad(int i) const; // ground truth from the ODE hinge
  double tilt_rad() const;             // ground truth: body up-axis vs world vertical
  double roll_rad() const;             // about x, positive = left side up
  double pitch_rad() const;            // about y
  double yaw_rad() const;              // heading about world z: the support's ball joint lets it turn
  // The push on the body now (N), horizontal along the body's heading: + from behind.
  double push_n() const { return push_n_; }
  // Ground truth: the centre of disc `side` (0 = left, 1 = right) in the world frame (m).
  void disc_centre_m(int side, double out[3]) const;

  const MegaParams& params() const { return params_; }

 private:
  struct Ode;
  void collide(void* g1, void* g2);
  void settle();
  void drive_joints();
  void update_accel();

  MegaParams params_;
  std::unique_ptr<Ode> ode_;
  Stepper28byj48 steppers_[kJoints];
  Adxl345Model accel_;
  PushSchedule pushes_;
  double push_n_ = 0.0;
  bool settled_ = false;
  uint64_t steps_ = 0;
  double prev_point_vel_[3] = {0.0, 0.0, 0.0};
};

}  // namespace gaitlab::sim
