// Odometry for the drive: the pose in the global frame F5 integrated from the
// encoder counts with kiwi::model::WheelOdometry (exact SE(2) steps).
//
// The tick only sums the counts as integers (EncoderTotals, exact) and
// publishes the totals; the main loop integrates them here, so no double
// arithmetic runs in the tick. Counts are integrated every batch_ticks ticks;
// the pose is double because a float position of a few hundred metres has a
// resolution comparable to one tick's travel, and rounding would bias the
// sum. A batch of 10 ms costs nothing in accuracy (the step is exact for a
// constant twist). The pose telemetry gets a float copy (PoseReport), made
// here, so the CAN poll converts nothing.
#pragma once

#include <array>
#include <cstdint>

#include "kiwi/model/kinematics.hpp"
#include "kiwi/model/odometry.hpp"

namespace kiwi::firmware {

using Pose = model::Pose<double>;

// What the tick publishes: every encoder count since the start per wheel
// (modulo 2^32) and the ticks that counted them. Differences of two totals
// are exact as long as the consumer looks at least every 2^31 counts.
struct EncoderTotals {
  std::array<std::uint32_t, 3> counts{};
  std::uint32_t ticks = 0;
};

// The pose as the telemetry sends it.
struct PoseReport {
  float x_m = 0.0F;
  float y_m = 0.0F;
  float heading_rad = 0.0F;
};

class Odometry {
 public:
  Odometry(const model::Geometry& geometry, double rad_per_count, std::uint32_t batch_ticks)
      : forward_(model::robot_twist_from_wheels_matrix<double>(geometry)),
        odometry_(forward_),
        rad_per_count_(rad_per_count),
        batch_ticks_(batch_ticks == 0 ? 1 : batch_ticks) {}

  // The drive's: `counts_per_wheel_rev` encoder counts a wheel turn (none:
  // the pose stays put), integrated every kDriveBatchUs of ticks.
  static constexpr std::uint32_t kDriveBatchUs = 10000;
  static Odometry for_drive(const model::Geometry& geometry, float counts_per_wheel_rev,
                            std::uint32_t tick_period_us) {
    return {geometry,
            counts_per_wheel_rev > 0.0F ? 6.283185307179586 / static_cast<double>(counts_per_wheel_rev) : 0.0,
            kDriveBatchUs / (tick_period_us == 0 ? 1U : tick_period_us)};
  }

  // The tick's newest totals. Returns true when a batch was integrated.
  bool update(const EncoderTotals& totals) {
    for (std::size_t w = 0; w < 3; ++w) {
      // Two's complement difference of wrapping totals.
      pending_counts_[w] += static_cast<std::int32_t>(totals.counts[w] - seen_.counts[w]);
    }
    pending_ticks_ += totals.ticks - seen_.ticks;
    seen_ = totals;
    if (pending_ticks_ < batch_ticks_) {
      return false;
    }
    odometry_.update(pending_increments());
    pending_counts_ = {};
    pending_ticks_ = 0;
    return true;
  }

  // The pose including the counts not yet integrated.
  [[nodiscard]] Pose pose() const {
    return pending_ticks_ == 0
               ? odometry_.pose()
               : model::advance_pose(odometry_.pose(), model::Twist<double>(forward_ * pending_increments()));
  }

  // The pose of the last integrated batch, for the telemetry.
  [[nodiscard]] PoseReport report() const {
    const Pose& pose = odometry_.pose();
    return {static_cast<float>(pose.x_m), static_cast<float>(pose.y_m), static_cast<float>(pose.heading_rad)};
  }

  // Starts again at `pose`; the totals seen so far are the new reference.
  void reset(const Pose& pose = {}) {
    odometry_.reset(pose);
    pending_counts_ = {};
    pending_ticks_ = 0;
  }

 private:
  [[nodiscard]] Eigen::Vector3d pending_increments() const {
    return Eigen::Vector3d(static_cast<double>(pending_counts_[0]), static_cast<double>(pending_counts_[1]),
                           static_cast<double>(pending_counts_[2])) *
           rad_per_count_;
  }
  Eigen::Matrix3d forward_;  // T_robot: body displacement from wheel increments
  model::WheelOdometry<double, 3> odometry_;
  double rad_per_count_;
  std::uint32_t batch_ticks_;
  EncoderTotals seen_;
  std::array<std::int32_t, 3> pending_counts_{};
  std::uint32_t pending_ticks_ = 0;
};

}  // namespace kiwi::firmware
