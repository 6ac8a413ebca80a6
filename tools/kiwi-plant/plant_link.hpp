// The plant's end of the HIL exchange over CAN (see docs/hil.md, "Lock-step"):
// the plant sends one sensor sample (HilSensorEncoders + HilSensorAnalog with
// one sequence number), the drive answers with one HilActuator carrying the
// same sequence number.
//
// Lock-step: exchange() sends sample n and waits for actuator n. Simulated time
// only advances when the answer is in, so a stalled process (or a UML hiccup of
// tens of milliseconds) costs wall time, never correctness. If no answer comes
// within the retransmit timeout the same sample is sent again (the drive
// answers a repeated sequence with its previous actuator frame, without a
// second tick), so a frame lost to a full socket buffer, the sample or its
// answer, is recovered. The timeout counts time this process was awake
// (WatchedTimeout), so a stall of the machine is not taken for a lost frame.
//
// Free-running: publish() sends a sample every real-time period; take_answer()
// reports whether the answer to the latest sample has arrived. The caller
// counts a missed deadline when it has not by the next period.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "kiwi/board/lockstep_timing.hpp"
#include "kiwi/board/socket_can.hpp"
#include "kiwi/hal/pwm.hpp"
#include "kiwi/hal/timing.hpp"

namespace kiwi::hil {

struct SensorSample {
  std::array<std::uint16_t, 3> encoder_counts{};
  std::array<float, 3> motor_current_a{};
  float bus_voltage_v = 0.0F;
  bool currents_valid = true;
};

struct ActuatorCommand {
  std::array<float, 3> duty{};
  hal::BridgeMode mode = hal::BridgeMode::coast;
};

struct LinkStatistics {
  std::uint64_t exchanges = 0;        // completed: sample n answered by actuator n
  std::uint64_t retransmits = 0;      // samples sent again after the timeout
  std::uint64_t startup_offers = 0;   // first sample offered again while no drive answered yet
  std::uint64_t late_duplicates = 0;  // answers to an already completed sample
  std::uint64_t out_of_order = 0;     // answers with any other sequence number
  std::uint64_t undecodable = 0;      // actuator-id frames of the wrong length or range
  std::uint64_t send_failures = 0;    // socket refused a frame (queue full)
  std::uint64_t answers_dropped = 0;  // ignored on request, as if the bus had lost them
};

class PlantLink {
 public:
  PlantLink(board::SocketCan& bus, std::uint8_t node_id, const hal::MonotonicClock& wall_clock);

  // Lock-step exchange. false: no answer for give_up_after_us of wall time (drive gone).
  bool exchange(const SensorSample& sample, ActuatorCommand& answer, std::uint32_t retransmit_after_us,
                std::uint64_t give_up_after_us);

  // Free-running: send the next sample now.
  void publish(const SensorSample& sample);
  // Reads every pending frame; true (and answer filled) when the answer to the
  // latest published sample is among them.
  bool take_answer(ActuatorCommand& answer);
  // Ignores the next answer to the sample in flight, as if the bus had lost
  // it: the retransmit must recover it (kiwi-plant --drop-answer-at).
  void drop_next_answer() { drop_next_answer_ = true; }

  [[nodiscard]] const LinkStatistics& statistics() const { return statistics_; }
  // Round trip of every completed exchange but the first (which includes the
  // drive's start-up), first send to answer, in µs.
  [[nodiscard]] const std::vector<std::uint32_t>& round_trips_us() const { return round_trips_us_; }
  void reserve_round_trips(std::size_t count) { round_trips_us_.reserve(count); }

 private:
  void send_sample(const SensorSample& sample, std::uint8_t sequence);
  enum class Answer { none, current, other };
  Answer read_answer(ActuatorCommand& answer);

  board::SocketCan& bus_;
  std::uint8_t node_id_;
  const hal::MonotonicClock& wall_clock_;
  std::uint8_t sequence_ = 0;  // of the sample in flight
  bool in_flight_ = false;
  bool answered_ = false;
  bool drop_next_answer_ = false;
  std::uint64_t sent_at_us_ = 0;
  LinkStatistics statistics_{};
  std::vector<std::uint32_t> round_trips_us_;
};

// Median, 99th percentile and maximum of a set of durations.
struct LatencySummary {
  std::uint32_t median_us = 0;
  std::uint32_t p99_us = 0;
  std::uint32_t max_us = 0;
  std::size_t count = 0;
};
LatencySummary summarize(std::vector<std::uint32_t> samples_us);

}  // namespace kiwi::hil
