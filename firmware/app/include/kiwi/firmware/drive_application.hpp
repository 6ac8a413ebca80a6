// The drive application: the composition of its parts on one board, through
// the HAL interfaces.
//   drive tick           sensors -> controller -> outputs, safety checks (drive_tick.hpp)
//   stop supervisor      quick stop, controlled and immediate stops (stop_supervisor.hpp)
//   frame dispatcher     CAN in, bad-input counting (frame_dispatcher.hpp)
//   motion command       command frames, timeout, reference ramp (motion_command.hpp)
//   telemetry scheduler  periodic frames, heartbeat on change (telemetry_scheduler.hpp)
//   parameter server     parameters over CAN and flash (parameter_server.hpp)
//   odometry             the pose from the tick's encoder totals, in the main loop (odometry.hpp)
//   twist estimate       the telemetry's twist from the wheel speeds, in the main loop (twist_estimate.hpp)
//   capture recorder     the tick's signals at the control rate (capture_recorder.hpp)
//   capture download     the capture over CAN, by frame, CRC-checked (capture_download.hpp)
//   excitation run       excitations the drive runs itself, bounded (excitation_run.hpp)
//   gain sets            compiled-in or uploaded over CAN, chosen at enable (gain_sets.hpp)
//   store job            flash writes in the main loop, answered by the CAN poll (store_job.hpp)
//   HIL link             a HIL board's sensor link: its node id and counters (hil_link.hpp)
// and the CiA 402 state machine (state_machine.hpp). The controller is any
// DriveControllerContract (drive_controller_contract.hpp).
//
// Threading: on_tick() and poll_can() share state without locks and must not
// preempt each other. Call both from one context: e.g. the tick interrupt runs
// on_tick() then poll_can(), or a main loop runs poll_can() and calls on_tick()
// when the tick is due (a host process does that; a HIL board calls on_tick()
// once per sensor sample). run_background() is the main loop's: it shares
// nothing with the other two but lock-free hand-overs: the slots
// (spsc_slot.hpp) of the tick's encoder totals and wheel speeds, the pose
// report and the twist estimate, and the store job, whose data the CAN poll
// leaves alone while it is pending. So the tick and the CAN poll may preempt it.
#pragma once

#include <Eigen/Core>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

#include "kiwi/firmware/app_config.hpp"
#include "kiwi/firmware/capture_download.hpp"
#include "kiwi/firmware/capture_recorder.hpp"
#include "kiwi/firmware/drive_controller_contract.hpp"
#include "kiwi/firmware/drive_tick.hpp"
#include "kiwi/firmware/excitation_run.hpp"
#include "kiwi/firmware/frame_dispatcher.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/gain_sets.hpp"
#include "kiwi/firmware/hil_link.hpp"
#include "kiwi/firmware/motion_command.hpp"
#include "kiwi/firmware/odometry.hpp"
#include "kiwi/firmware/parameter_server.hpp"
#include "kiwi/firmware/spsc_slot.hpp"
#include "kiwi/firmware/state_machine.hpp"
#include "kiwi/firmware/stop_supervisor.hpp"
#include "kiwi/firmware/store_job.hpp"
#include "kiwi/firmware/telemetry_scheduler.hpp"
#include "kiwi/firmware/twist_estimate.hpp"
#include "kiwi/hal/board.hpp"
#include "kiwi/hal/sensor_link.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::firmware {

// `TickHardware`: what the tick calls every period (drive_tick.hpp,
// TickBoard): the Board's interfaces, or a board's own final classes
// (hal::TickParts) so the tick's calls are direct.
template <DriveControllerContract Controller, TickBoard TickHardware = hal::Board>
class DriveApplication final : public hal::TickHandler {
 public:
  // `link`: the board's sensor link when its sensors arrive over one (HIL).
  // `capture_storage`: the capture buffer, sized and owned by the composition
  // root (empty: this image records nothing).
  // It delegates to the constructor below, which initialises every field
  // (clang-tidy does not follow the delegation).
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-member-init): a delegating constructor
  DriveApplication(const hal::Board& board, Controller& controller, const AppConfig& config,
                   hal::SensorLink* link = nullptr, std::span<CaptureSample> capture_storage = {}) requires
      std::same_as<TickHardware, hal::Board>
      : DriveApplication(board, board, controller, config, link, capture_storage) {}

  // The same with the tick's parts by their own types (`tick_hardware`: the
  // same devices as `board`'s).
  DriveApplication(const hal::Board& board, const TickHardware& tick_hardware, Controller& controller,
                   const AppConfig& config, hal::SensorLink* link = nullptr,
                   std::span<CaptureSample> capture_storage = {})
      : board_(board),
        link_(link),
        controller_(controller),
        config_(config),
        parameters_(board.flash, config.tick_period_us),
        sender_(board.can, bad_input_),
        dispatcher_(board.can, bad_input_),
        stops_(state_machine_),
        telemetry_(parameters_.parameters(), config.tick_period_us, config.cycles_per_us),
        capture_(capture_storage),
        download_(capture_),
        wheel_from_twist_(model::wheel_speeds_from_twist_matrix<float>(config.geometry)),
        excitation_(capture_, motion_, state_machine_, wheel_from_twist_, config),
        tick_(tick_hardware, link, controller, config_,
              {state_machine_, stops_, motion_, parameters_, excitation_}),
        gains_(controller, parameters_.store(), parameters_.limits(), config.tick_period_us),
        odometry_(
            Odometry::for_drive(config.geometry, config.encoder_counts_per_wheel_rev, config.tick_period_us)),
        twist_estimate_(model::robot_twist_from_wheels_matrix<float>(config.geometry)) {}

  // Loads the parameters, programs the CAN filters, puts the outputs in a safe
  // state and finishes initialisation (state switch on disabled). Does not
  // start the tick: start() does, or the board calls on_tick() itself.
  void begin() {
    parameters_.load(sender_);
    gains_.load();
    link_.address(sender_.node_id());
    dispatcher_.program_filters();
    tick_.begin();
    if (config_.watchdog_timeout_ms > 0) {
      board_.watchdog.start(config_.watchdog_timeout_ms);
    }
    state_machine_.initialised();
  }

  void start() {
    begin();
    board_.tick.start(config_.tick_period_us, *this);
  }

  // One control period.
  void on_tick() override { tick_.run(); }

  // Handles up to max_frames_per_poll received frames and sends what is due.
  void poll_can() {
    store_job_.answer(sender_);  // first: a request in this poll sees the write done
    dispatcher_.poll(*this, sender_.node_id(), config_.max_frames_per_poll);
    link_.poll(bad_input_, dispatcher_, sender_);
    const DriveStatus status{state_machine_.state(),           state_machine_.faults(), motion_.mode(),
                             tick_.report().voltage_saturated, motion_.limited(),       link_.present(),
                             parameters_.from_defaults(),      motion_.seen()};
    const BusReport bus{board_.can.state(), board_.can.error_counters(), dispatcher_.bus_off_count(),
                        dispatcher_.received_frames(), sender_.sent_frames()};
    if (pose_reports_.take()) {
      pose_report_ = pose_reports_.readable();
    }
    telemetry_.poll(tick_.tick_count(), status, tick_.report(), pose_report_, twist_estimate_, bad_input_,
                    bus, sender_);
    download_.poll(excitation_.result(), sender_);
  }

  // The main loop's work: integrates the pose from the encoder totals the
  // tick published (double precision, off the tick and the CAN poll), hands
  // the telemetry its float copy after each integrated batch, turns the
  // tick's wheel speeds into the estimated twist, and runs a queued flash write.
  void run_background() {
    if (tick_.handover().take()) {
      const TickHandover& handed = tick_.handover().readable();
      const Vector3f& body_twist = twist_estimate_.update(handed.wheel_speed_rad_s);
      if (odometry_.update(handed.encoder_totals)) {
        pose_reports_.publish(odometry_.report());
        excitation_.check_excursion(odometry_.pose(), body_twist);
      }
    }
    store_job_.run();
  }

  [[nodiscard]] DriveState state() const { return state_machine_.state(); }
  [[nodiscard]] std::uint16_t faults() const { return state_machine_.faults(); }
  [[nodiscard]] protocol::DriveMode mode() const { return motion_.mode(); }
  // An excursion's brake holds the wheels (excitation_run.hpp).
  [[nodiscard]] bool motion_braking() const { return motion_.braking(); }
  [[nodiscard]] const Parameters& parameters() const { return parameters_.parameters(); }
  [[nodiscard]] bool parameters_from_defaults() const { return parameters_.from_defaults(); }
  [[nodiscard]] const BadInputCounters& bad_input() const { return bad_input_; }
  [[nodiscard]] std::uint8_t node_id() const { return sender_.node_id(); }
  // The tick: its count, report (tick_report.hpp) and current offsets.
  [[nodiscard]] const DriveTick<Controller, TickHardware>& tick() const { return tick_; }
  // As of the last run_background() (main loop).
  [[nodiscard]] Pose pose() const { return odometry_.pose(); }
  [[nodiscard]] CaptureRecorder& capture() { return capture_; }
  [[nodiscard]] ExcitationResult excitation_result() const { return excitation_.result(); }
  [[nodiscard]] const GainSets<Controller>& gains() const { return gains_; }
  [[nodiscard]] bool storing() const { return store_job_.pending(); }  // a flash write queued or running

  // What the frame dispatcher hands over (FrameReceiver).
  void on_emergency_stop() { stops_.raise(protocol::fault::emergency_stop); }

  bool on_state_command(const protocol::StateCommand& message) {
    const auto command = static_cast<StateCommandCode>(message.command);
    const auto mode = static_cast<protocol::DriveMode>(message.mode);
    const DriveState before = state_machine_.state();
    // An enable needs its gain set (prepare_enable); modes change through switched on.
    const bool enable_refused = command == StateCommandCode::enable_operation &&
                                ((before == DriveState::switched_on && !prepare_enable(mode)) ||
                                 (before == DriveState::operation_enabled && mode != motion_.mode()));
    const RequestResult result = enable_refused ? RequestResult::refused : state_machine_.request(command);
    if (result == RequestResult::refused) {
      count(bad_input_.wrong_state);
      return false;
    }
    if (result == RequestResult::applied && before == DriveState::fault) {
      tick_.restart_checks();  // fault reset: every trip timer starts again
      stops_.clear();
    }
    if (!state_machine_.power_stage_on()) {
      motion_.stop();
    }
    return true;
  }

  bool on_motion_command(protocol::DriveMode mode, const Vector3f& value, std::uint8_t alive) {
    return motion_.accept(mode, value, alive, state_machine_.motion_allowed(), parameters_.limits(),
                          wheel_from_twist_, bad_input_);
  }

  bool on_capture_request(const protocol::CaptureRequest& message) {
    const auto operation = static_cast<protocol::CaptureOperation>(message.operation);
    if (operation == protocol::CaptureOperation::excite || operation == protocol::CaptureOperation::abort) {
      return excitation_.command(message, parameters_.limits(), bad_input_);
    }
    return download_.request(message, bad_input_);
  }

  bool on_gain_upload_request(const protocol::GainUploadRequest& message) {
    return gains_.request(message, state_machine_.power_stage_on(), store_job_, bad_input_, sender_);
  }

  bool on_gain_upload_data(const protocol::GainUploadData& message) {
    return gains_.data(message, bad_input_);
  }

  bool on_parameter_request(const protocol::ParameterRequest& message) {
    const bool changed =
        parameters_.serve(message, state_machine_.power_stage_on(), store_job_, bad_input_, sender_);
    if (changed) {
      telemetry_.restart(tick_.tick_count());  // a shorter period applies now
      link_.address(sender_.node_id());
    }
    return changed;
  }

 private:
  // Before transition 4: gain set, fresh controller, zero reference, timers.
  // Not while a flash write is pending (it may be building the uploaded set).
  bool prepare_enable(protocol::DriveMode mode) {
    const auto gain_set = static_cast<std::size_t>(parameters_.parameters().whole(ParameterIndex::gain_set));
    if (store_job_.pending() || !gains_.select(controller_, gain_set, sender_)) {
      return false;
    }
    controller_.reset();
    tick_.use_winding_constants(gains_.winding_in_use(config_.motor_constants));
    motion_.start(mode);
    stops_.clear();
    tick_.restart_sensor_watch();
    return true;
  }

  hal::Board board_;
  HilLink link_;
  Controller& controller_;
  AppConfig config_;
  BadInputCounters bad_input_;
  ParameterServer parameters_;
  FrameSender sender_;
  FrameDispatcher dispatcher_;
  DriveStateMachine state_machine_;
  StopSupervisor stops_;
  MotionCommand motion_;
  TelemetryScheduler telemetry_;
  CaptureRecorder capture_;
  CaptureDownload download_;
  Eigen::Matrix3f wheel_from_twist_;
  ExcitationRun excitation_;
  DriveTick<Controller, TickHardware> tick_;
  GainSets<Controller> gains_;
  StoreJob store_job_;
  Odometry odometry_;                  // the main loop's
  TwistEstimate twist_estimate_;       // main loop -> CAN poll
  SpscSlot<PoseReport> pose_reports_;  // main loop -> CAN poll
  PoseReport pose_report_;             // the CAN poll's copy
};

}  // namespace kiwi::firmware
