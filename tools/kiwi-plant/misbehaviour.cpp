#include "misbehaviour.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace kiwi::hil {

namespace {

constexpr double kGravityM_s2 = 9.81;

std::size_t channel(const std::string& option, const std::string& text) {
  if (text == "1" || text == "2" || text == "3") {
    return static_cast<std::size_t>(text[0] - '1');
  }
  throw std::invalid_argument(option + " wants a channel 1..3, not '" + text + "'");
}

}  // namespace

bool parse_misbehaviour_option(const std::string& option, const std::string& value,
                               Misbehaviour& misbehaviour) {
  WiringFaults& f = misbehaviour.faults;
  if (option == "--reverse-motor") {
    f.motor_reversed[channel(option, value)] = true;
  } else if (option == "--reverse-encoder") {
    f.encoder_reversed[channel(option, value)] = true;
  } else if (option == "--dead-encoder") {
    f.dead_encoder[channel(option, value)] = true;
  } else if (option == "--open-lead") {
    f.open_lead[channel(option, value)] = true;
  } else if (option == "--swap-motors") {
    const auto comma = value.find(',');
    if (comma == std::string::npos) {
      throw std::invalid_argument("--swap-motors wants two channels A,B, not '" + value + "'");
    }
    const std::size_t a = channel(option, value.substr(0, comma));
    const std::size_t b = channel(option, value.substr(comma + 1));
    if (a == b) {
      throw std::invalid_argument("--swap-motors wants two different channels");
    }
    std::swap(f.motor_of_channel[a], f.motor_of_channel[b]);
  } else if (option == "--wheel-param") {
    const auto colon = value.find(':');
    const auto equals = value.find('=');
    if (colon == std::string::npos || equals == std::string::npos || equals < colon) {
      throw std::invalid_argument("--wheel-param wants N:NAME=VALUE, not '" + value + "'");
    }
    WheelOverride o;
    o.wheel = channel(option, value.substr(0, colon));
    o.name = value.substr(colon + 1, equals - colon - 1);
    std::size_t used = 0;
    const std::string number = value.substr(equals + 1);
    try {
      o.value = std::stod(number, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != number.size() || !(o.value > 0.0) || !std::isfinite(o.value)) {
      throw std::invalid_argument("--wheel-param wants a positive number after '=', not '" + number + "'");
    }
    misbehaviour.overrides.push_back(o);
    apply_overrides(model::Parameters{}, {o});  // rejects an unknown name now, not at start-up
  } else if (option == "--wheel-grip") {
    const auto colon = value.find(':');
    if (colon == std::string::npos) {
      throw std::invalid_argument("--wheel-grip wants N:MU, not '" + value + "'");
    }
    const std::size_t wheel = channel(option, value.substr(0, colon));
    const std::string number = value.substr(colon + 1);
    std::size_t used = 0;
    double mu = 0.0;
    try {
      mu = std::stod(number, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != number.size() || !(mu > 0.0) || !std::isfinite(mu)) {
      throw std::invalid_argument("--wheel-grip wants a positive friction coefficient after ':', not '" +
                                  number + "'");
    }
    misbehaviour.grip_coefficient[wheel] = mu;
  } else {
    return false;
  }
  return true;
}

model::Parameters apply_overrides(const model::Parameters& parameters,
                                  const std::vector<WheelOverride>& overrides) {
  model::Parameters p = parameters;
  for (const auto& o : overrides) {
    auto& m = p.motors[o.wheel];
    if (o.name == "R") {
      m.resistance_ohm = o.value;
    } else if (o.name == "L") {
      m.inductance_h = o.value;
    } else if (o.name == "k_m") {
      m.torque_constant_nm_per_a = o.value;
      m.speed_constant_v_s_per_rad = o.value;
    } else if (o.name == "Theta_Sigma") {
      m.resultant_inertia_kg_m2 = o.value;
    } else if (o.name == "B_Sigma") {
      m.resultant_damping_nm_s_per_rad = o.value;
    } else {
      throw std::invalid_argument("--wheel-param: unknown NAME '" + o.name +
                                  "' (R, L, k_m, Theta_Sigma or B_Sigma)");
    }
  }
  return p;
}

control::PlantEffects with_grip(const control::PlantEffects& effects, const Misbehaviour& misbehaviour,
                                const model::Parameters& parameters) {
  control::PlantEffects out = effects;
  const double normal_load_n = parameters.body.mass_kg * kGravityM_s2 / 3.0;
  for (std::size_t w = 0; w < 3; ++w) {
    if (std::isfinite(misbehaviour.grip_coefficient[w])) {
      out.wheel_slip = true;
      out.traction_limit_nm[w] =
          misbehaviour.grip_coefficient[w] * normal_load_n * parameters.geometry.wheel_radius_m;
    }
  }
  return out;
}

std::string describe(const Misbehaviour& misbehaviour) {
  const WiringFaults& f = misbehaviour.faults;
  std::string out;
  const auto add = [&out](const std::string& text) { out += (out.empty() ? "" : ", ") + text; };
  for (std::size_t c = 0; c < 3; ++c) {
    const std::string n = std::to_string(c + 1);
    if (f.motor_reversed[c]) {
      add("motor " + n + " reversed");
    }
    if (f.encoder_reversed[c]) {
      add("encoder " + n + " reversed");
    }
    if (f.dead_encoder[c]) {
      add("encoder " + n + " dead");
    }
    if (f.open_lead[c]) {
      add("motor " + n + " open");
    }
    if (f.motor_of_channel[c] > c) {
      add("motors " + n + " and " + std::to_string(f.motor_of_channel[c] + 1) + " swapped");
    }
  }
  for (std::size_t w = 0; w < 3; ++w) {
    if (std::isfinite(misbehaviour.grip_coefficient[w])) {
      add("wheel " + std::to_string(w + 1) +
          " grip mu = " + std::to_string(misbehaviour.grip_coefficient[w]));
    }
  }
  for (const auto& o : misbehaviour.overrides) {
    add("wheel " + std::to_string(o.wheel + 1) + " " + o.name + " = " + std::to_string(o.value));
  }
  return out;
}

}  // namespace kiwi::hil
