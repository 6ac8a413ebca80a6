// Physical parameters of a Kiwi (three-omni-wheel) drivetrain, in SI units.
//
// Names follow Table A1 of Raj & Czmerk (2017). The drive-block parameters are
// given "as printed" in the paper's eq. (29): Θ_Σ and B_Σ are the resultant
// inertia and damping of one driving block in the paper's convention, which is
// a reflected-inertia motor model with motor-side inertia n1·Θ_Σ and motor-side
// damping n1·B_Σ (see drivetrain.hpp).
#pragma once

#include <array>
#include <cstddef>

namespace kiwi::model {

inline constexpr std::size_t kWheelCount = 3;

struct DriveBlock {
  double inductance_h = 0.0;                    // L_i
  double resistance_ohm = 0.0;                  // R_i
  double torque_constant_nm_per_a = 0.0;        // k_m,t,i
  double speed_constant_v_s_per_rad = 0.0;      // k_m,e,i (Table A1 gives V/rpm)
  double resultant_inertia_kg_m2 = 0.0;         // Θ_Σi, paper convention
  double resultant_damping_nm_s_per_rad = 0.0;  // B_Σi, paper convention
};

struct Geometry {
  double pitch_radius_m = 0.0;  // l: centre of mass to wheel centre
  double half_angle_rad = 0.0;  // β: angle between ξ and n1 (and ξ and n3)
  double wheel_radius_m = 0.0;  // r
};

struct Body {
  double mass_kg = 0.0;        // m_r
  double radius_m = 0.0;       // R_r (cylinder model, eq. 22)
  double height_m = 0.0;       // h_r
  double wheel_mass_kg = 0.0;  // m_wheel (not used by eq. 23; kept for completeness)

  // Θ_z of the cylinder model, eq. (22): the zz entry of the body's inertia.
  [[nodiscard]] constexpr double yaw_inertia_kg_m2() const { return 0.5 * mass_kg * radius_m * radius_m; }
};

// What the observer and firmware need beside Table A1.
struct DriveElectronics {
  double encoder_counts_per_motor_rev = 0.0;  // quadrature counts (x4) per motor revolution
  double current_noise_a = 0.0;               // 1-sigma current-sense noise
  double bus_voltage_v = 0.0;                 // nominal supply
  double current_limit_a = 0.0;               // per motor, continuous
  double wheel_speed_limit_rad_s = 0.0;       // per wheel
};

struct Parameters {
  Geometry geometry;
  Body body;
  std::array<DriveBlock, kWheelCount> motors{};
  // n1 of eq. (29): wheel speed / motor speed (< 1 is a reduction). For a robot
  // with more stages (Robotino's planetary gear n2) this is the product of all.
  double gear_ratio = 0.0;
  DriveElectronics electronics;

  // Encoder counts per wheel revolution, the resolution the observer sees.
  [[nodiscard]] double encoder_counts_per_wheel_rev() const {
    return electronics.encoder_counts_per_motor_rev / gear_ratio;
  }
};

}  // namespace kiwi::model
