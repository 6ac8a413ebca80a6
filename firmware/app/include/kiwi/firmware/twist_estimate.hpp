// The estimated body twist for the telemetry, from the tick's wheel speeds
// (handed over with its encoder totals, drive_tick.hpp): the main loop turns
// the newest into the twist (a 3x3 product: soft float on an FPU-less core,
// so neither in the tick nor in the bounded CAN poll) and hands it to the CAN
// poll through a lock-free slot (spsc_slot.hpp), so the CAN poll may
// preempt the main loop.
#pragma once

#include <Eigen/Core>

#include "kiwi/firmware/motion_limits.hpp"
#include "kiwi/firmware/spsc_slot.hpp"

namespace kiwi::firmware {

class TwistEstimate {
 public:
  // `twist_from_wheel`: the geometry's wheel speeds -> body twist.
  explicit TwistEstimate(const Eigen::Matrix3f& twist_from_wheel) : twist_from_wheel_(twist_from_wheel) {}

  // The main loop: the twist of the tick's newest wheel speeds, published and returned.
  const Vector3f& update(const Vector3f& wheel_speed_rad_s) {
    newest_ = twist_from_wheel_ * wheel_speed_rad_s;
    twists_.publish(newest_);
    return newest_;
  }

  // The CAN poll: the newest twist the main loop made (zero before the first).
  [[nodiscard]] const Vector3f& latest() {
    if (twists_.take()) {
      twist_ = twists_.readable();
    }
    return twist_;
  }

 private:
  Eigen::Matrix3f twist_from_wheel_;
  Vector3f newest_ = Vector3f::Zero();  // the main loop's
  SpscSlot<Vector3f> twists_;           // main loop -> CAN poll
  Vector3f twist_ = Vector3f::Zero();   // the CAN poll's copy
};

}  // namespace kiwi::firmware
