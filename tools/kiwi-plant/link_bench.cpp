// kiwi-hil-link-bench: wall-clock exchange rate and round-trip latency of the
// lock-step HIL exchange over a SocketCAN interface, without the firmware.
//
// Two processes: the parent is the plant (PlantLink, as in kiwi-plant), the
// child a minimal drive that answers each complete sensor sample with an
// actuator frame, exactly as the firmware's HIL mode does (including the
// answer-again rule for a retransmitted sample). What is timed is the bus
// path: two frames out, one back, through the kernel, per exchange.
//
// usage: kiwi-hil-link-bench [--can vcan0] [--exchanges 20000] [--node-id 1]
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "command_line.hpp"
#include "kiwi/board/host_clock.hpp"
#include "kiwi/board/socket_can.hpp"
#include "kiwi/protocol/frames.hpp"
#include "plant_link.hpp"

namespace {

std::uint64_t monotonic_us() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000U +
         static_cast<std::uint64_t>(now.tv_nsec) / 1000U;
}

int run_echo_drive(const char* interface_name, std::uint8_t node_id, std::uint64_t exchanges) {
  kiwi::board::SocketCan bus;
  if (!bus.open(interface_name)) {
    std::fprintf(stderr, "echo drive: %s\n", bus.error());
    return 1;
  }
  const kiwi::hal::CanFilter sensors[] = {
      {static_cast<std::uint16_t>(kiwi::protocol::HilSensorEncoders::kBaseId + node_id), 0x7FF},
      {static_cast<std::uint16_t>(kiwi::protocol::HilSensorAnalog::kBaseId + node_id), 0x7FF}};
  bus.set_filters(sensors, 2);
  int encoders_sequence = -1;
  int analog_sequence = -1;
  int answered_sequence = -1;
  std::uint64_t answered = 0;
  kiwi::hal::CanFrame answer;
  while (answered < exchanges) {
    if (!bus.wait_readable(2'000'000)) {
      return 0;  // the plant is done
    }
    kiwi::hal::CanFrame frame;
    while (bus.receive(frame)) {
      kiwi::protocol::HilSensorEncoders encoders;
      kiwi::protocol::HilSensorAnalog analog;
      if (kiwi::protocol::decode(frame, encoders) == kiwi::protocol::DecodeStatus::ok &&
          frame.id == kiwi::protocol::HilSensorEncoders::kBaseId + node_id) {
        encoders_sequence = encoders.sequence;
      } else if (kiwi::protocol::decode(frame, analog) == kiwi::protocol::DecodeStatus::ok) {
        analog_sequence = analog.sequence;
      }
      if (encoders_sequence < 0 || encoders_sequence != analog_sequence) {
        continue;  // sample not complete yet
      }
      if (encoders_sequence != answered_sequence) {
        kiwi::protocol::HilActuator actuator;
        actuator.duty_1 = static_cast<float>(encoders.encoder_count_1 % 100) * 0.01F;
        actuator.bridge_mode = static_cast<std::uint8_t>(kiwi::protocol::BridgeModeCode::drive);
        actuator.sequence = static_cast<std::uint8_t>(encoders_sequence);
        kiwi::protocol::encode(actuator, node_id, answer);
        answered_sequence = encoders_sequence;
        ++answered;
      }
      bus.send(answer);  // a repeated sample gets the same answer again
      encoders_sequence = -1;
    }
  }
  return 0;
}

int run_main(int argc, char** argv) {
  std::string interface_name = "vcan0";
  std::uint64_t exchanges = 20000;
  unsigned node_id = 1;
  CLI::App app{"kiwi-hil-link-bench: round trips of the lock-step link against an echo drive",
               "kiwi-hil-link-bench"};
  app.add_option("--can", interface_name, "SocketCAN interface")->option_text("IFACE");
  app.add_option("--exchanges", exchanges, "round trips to time")->option_text("N");
  app.add_option("--node-id", node_id, "node id (0..15)")->option_text("N")->check(CLI::Range(0U, 15U));
  kiwi::tools::parse_or_exit(app, argc, argv, [](const std::string& why) {
    std::fprintf(
        stderr,
        "kiwi-hil-link-bench: %s\nusage: kiwi-hil-link-bench [--can IFACE] [--exchanges N] [--node-id N]\n",
        why.c_str());
    std::exit(2);
  });
  kiwi::board::SocketCan bus;
  if (!bus.open(interface_name.c_str())) {
    std::fprintf(stderr, "kiwi-hil-link-bench: %s\n", bus.error());
    return 1;
  }
  const pid_t drive = ::fork();
  if (drive == 0) {
    ::_exit(run_echo_drive(interface_name.c_str(), static_cast<std::uint8_t>(node_id), exchanges));
  }
  kiwi::board::HostClock clock;
  kiwi::hil::PlantLink link{bus, static_cast<std::uint8_t>(node_id), clock};
  link.reserve_round_trips(exchanges);
  ::usleep(200'000);  // let the drive process open its socket
  kiwi::hil::SensorSample sample;
  sample.bus_voltage_v = 24.0F;
  kiwi::hil::ActuatorCommand answer;
  const std::uint64_t start_us = monotonic_us();
  std::uint64_t done = 0;
  for (; done < exchanges; ++done) {
    sample.encoder_counts[0] = static_cast<std::uint16_t>(done);
    if (!link.exchange(sample, answer, 100'000, 5'000'000)) {
      std::fprintf(stderr, "kiwi-hil-link-bench: no answer for 5 s after %llu exchanges\n",
                   static_cast<unsigned long long>(done));
      break;
    }
  }
  const double elapsed_s = static_cast<double>(monotonic_us() - start_us) * 1e-6;
  int status = 0;
  ::waitpid(drive, &status, 0);
  const auto& stats = link.statistics();
  const auto latency = kiwi::hil::summarize(link.round_trips_us());
  std::printf("kiwi-hil-link-bench on %s: %llu exchanges in %.2f s = %.0f exchanges/s\n",
              interface_name.c_str(), static_cast<unsigned long long>(stats.exchanges), elapsed_s,
              static_cast<double>(stats.exchanges) / elapsed_s);
  std::printf("round trip (2 sensor frames out, 1 actuator frame back): median %u us, p99 %u us, max %u us\n",
              latency.median_us, latency.p99_us, latency.max_us);
  std::printf(
      "retransmits %llu, late duplicates %llu, out of order %llu, undecodable %llu, send failures %llu\n",
      static_cast<unsigned long long>(stats.retransmits),
      static_cast<unsigned long long>(stats.late_duplicates),
      static_cast<unsigned long long>(stats.out_of_order), static_cast<unsigned long long>(stats.undecodable),
      static_cast<unsigned long long>(stats.send_failures));
  return done == exchanges && stats.out_of_order == 0 ? 0 : 1;
}

}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-hil-link-bench", run_main, argc, argv, 1);
}
