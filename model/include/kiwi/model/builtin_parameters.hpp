// Parameter sets compiled into firmware images that cannot read a file. Each
// must equal its CSV twin in model/params/ (checked by host_tests/model).
#pragma once

#include "kiwi/model/constants.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::model {

// Table A1 of Raj & Czmerk (2017), MOGI Ethon (model/params/ethon-paper.csv).
inline Parameters ethon_paper_parameters() {
  constexpr double kRpmToRadPerS = 2.0 * kPi / 60.0;
  Parameters p;
  p.geometry = Geometry{0.294, 60.0 * kPi / 180.0, 0.051};
  p.body = Body{40.0, 0.270, 0.800, 0.0};
  for (auto& motor : p.motors) {
    motor = DriveBlock{0.000201, 1.7, 0.0222, 0.0023 / kRpmToRadPerS, 0.024, 1.0};
  }
  p.gear_ratio = 0.127;
  p.electronics = DriveElectronics{2000.0, 0.02, 24.0, 10.0, 150.0};
  return p;
}

// model/params/ethon-realistic.csv: Table A1 with realistic drive blocks (with
// the printed inertia and damping the robot barely moves at 24 V).
inline Parameters ethon_realistic_parameters() {
  Parameters p = ethon_paper_parameters();
  for (auto& motor : p.motors) {
    motor.resultant_inertia_kg_m2 = 3.9e-5;
    motor.resultant_damping_nm_s_per_rad = 7.9e-5;
  }
  return p;
}

}  // namespace kiwi::model
