#include "board.hpp"

#include <cstring>

#include "board_config.hpp"
#include "core_registers.hpp"
#include "flash_ecc.hpp"
#include "pin_map.hpp"
#include "registers.hpp"

namespace kiwi::board {
namespace {

using namespace g474;  // NOLINT(google-build-using-namespace): register tables
using mmio::is_set;
using mmio::modify;
using mmio::wait_for;

constexpr std::uint32_t kReadyPolls = 200'000;  // ~5 ms at 170 MHz: every ready bit comes far sooner

void delay_cycles(std::uint32_t cycles) {
  for (std::uint32_t i = 0; i < cycles; i += 4U) {
    asm volatile("nop");
  }
}

// ---- clock tree -----------------------------------------------------------------

ClockSource g_clock_source = ClockSource::hsi_pll;

ClockSource init_clock_tree() {
  mmio::write(kRcc.APB1ENR1_PWREN, 1);
  (void)mmio::read(kRcc.APB1ENR1);  // the enable takes two AHB cycles

  // Wait states before the frequency goes up.
  modify(kFlash.ACR, kFlash.ACR_LATENCY.mask(),
         kFlash.ACR_LATENCY(flash_wait_states(kSysclkHz)) | kFlash.ACR_PRFTEN.set() | kFlash.ACR_ICEN.set() |
             kFlash.ACR_DCEN.set());
  (void)wait_for(kFlash.ACR_LATENCY, flash_wait_states(kSysclkHz), kReadyPolls);

  // Range 1 boost mode (R1MODE = 0) is needed above 150 MHz.
  mmio::write(kPwr.CR1_VOS, 0b01);
  (void)wait_for(kPwr.SR2_VOSF, 0, kReadyPolls);
  mmio::write(kPwr.CR5_R1MODE, 0);

  mmio::write(kRcc.CR_HSEON, 1);
  const bool hse = wait_for(kRcc.CR_HSERDY, 1, kReadyPolls);
  if (!hse) {
    mmio::write(kRcc.CR_HSEON, 0);  // no crystal fitted: 16 MHz HSI is on from reset
  }
  const PllSettings pll = hse ? kPllFromHse : kPllFromHsi;
  mmio::write(kRcc.PLLCFGR, kRcc.PLLCFGR_PLLSRC(hse ? 0b11U : 0b10U) | kRcc.PLLCFGR_PLLM(pll.m - 1U) |
                                kRcc.PLLCFGR_PLLN(pll.n) | kRcc.PLLCFGR_PLLR(pllr_field(pll.r)) |
                                kRcc.PLLCFGR_PLLREN.set());
  mmio::write(kRcc.CR_PLLON, 1);
  (void)wait_for(kRcc.CR_PLLRDY, 1, kReadyPolls);

  // Above 80 MHz the switch goes through AHB/2 for at least 1 us (RM0440 6.2.5).
  mmio::write(kRcc.CFGR,
              kRcc.CFGR_HPRE(0b1000) | kRcc.CFGR_PPRE1(0) | kRcc.CFGR_PPRE2(0) | kRcc.CFGR_SW(0b11));
  (void)wait_for(kRcc.CFGR_SWS, 0b11, kReadyPolls);
  delay_cycles(200);
  mmio::write(kRcc.CFGR_HPRE, 0);
  return hse ? ClockSource::hse_pll : ClockSource::hsi_pll;
}

// ---- pins -------------------------------------------------------------------------

void set_output(Signal signal, bool high) {
  const auto& entry = pin_of(signal);
  const auto& port = gpio_port(entry.port);
  mmio::write(port.BSRR,
              high ? gpio_bsrr_set(port, entry.pin).set() : gpio_bsrr_reset(port, entry.pin).set());
}

bool input_high(Signal signal) {
  const auto& entry = pin_of(signal);
  return is_set(gpio_idr(gpio_port(entry.port), entry.pin));
}

void init_pins() {
  mmio::write(kRcc.AHB2ENR, mmio::read(kRcc.AHB2ENR) | kRcc.AHB2ENR_GPIOAEN.set() |
                                kRcc.AHB2ENR_GPIOBEN.set() | kRcc.AHB2ENR_GPIOCEN.set());
  (void)mmio::read(kRcc.AHB2ENR);
  for (const auto& entry : kPinMap) {
    if (!configured_by_board(entry)) {
      continue;
    }
    const auto& port = gpio_port(entry.port);
    if (entry.mode == PinMode::output) {
      mmio::write(port.BSRR, gpio_bsrr_reset(port, entry.pin).set());  // low before it drives
    }
    mmio::write(gpio_afr(port, entry.pin), entry.alternate_function);
    mmio::write(gpio_otyper(port, entry.pin), 0);   // push-pull
    mmio::write(gpio_ospeedr(port, entry.pin), 2);  // high speed: sharp PWM and CAN edges
    mmio::write(gpio_pupdr(port, entry.pin), static_cast<std::uint32_t>(entry.pull));
    mmio::write(gpio_moder(port, entry.pin), static_cast<std::uint32_t>(entry.mode));
  }
}

// ---- FDCAN message RAM -----------------------------------------------------------------

volatile std::uint32_t* message_ram(std::uintptr_t offset) {
  return reinterpret_cast<volatile std::uint32_t*>(FdcanMessageRam::kSramCanBase + offset);
}

bool enter_can_configuration() {
  mmio::write(kFdcan1.CCCR_INIT, 1);
  if (!wait_for(kFdcan1.CCCR_INIT, 1, kReadyPolls)) {
    return false;
  }
  mmio::write(kFdcan1.CCCR_CCE, 1);
  return true;
}

void leave_can_configuration() {
  mmio::write(kFdcan1.CCCR_INIT, 0);  // CCE clears with INIT
}

// Standard filter element (RM0440 44.3.11): SFT = 2 classic id/mask, SFEC = 1 store in FIFO 0.
constexpr std::uint32_t standard_filter_element(const hal::CanFilter& filter) {
  return (2U << 30U) | (1U << 27U) | ((filter.id & 0x7FFU) << 16U) | (filter.mask & 0x7FFU);
}

PwmTick* g_tick = nullptr;

}  // namespace

// ---- DriveStage -----------------------------------------------------------------------

void DriveStage::init() {
  mmio::write(kRcc.APB2ENR_TIM1EN, 1);
  (void)mmio::read(kRcc.APB2ENR);
  mmio::write(kTim1.CR1, kTim1.CR1_CMS(0b01) | kTim1.CR1_ARPE.set());  // centre-aligned mode 1, ARR preloaded
  mmio::write(kTim1.PSC, 0);
  mmio::write(kTim1.ARR, kPwmArr);
  mmio::write(kTim1.RCR, 1);  // one update per full period; written before CEN: at the peak (RM0440 28.3.3)
  mmio::write(kTim1.CCMR1_Alternate,
              kTim1.CCMR1_Alternate_OC1M(kPwmMode1) | kTim1.CCMR1_Alternate_OC1PE.set() |
                  kTim1.CCMR1_Alternate_OC2M(kPwmMode1) | kTim1.CCMR1_Alternate_OC2PE.set());
  mmio::write(kTim1.CCMR2_Alternate,
              kTim1.CCMR2_Alternate_OC3M(kPwmMode1) | kTim1.CCMR2_Alternate_OC3PE.set() |
                  kTim1.CCMR2_Alternate_OC4M(kPwmMode1) | kTim1.CCMR2_Alternate_OC4PE.set());
  mmio::write(kTim1.CCR1, 0);
  mmio::write(kTim1.CCR2, 0);
  mmio::write(kTim1.CCR3, 0);
  mmio::write(kTim1.CCR4, kAdcTriggerCompare);
  mmio::write(kTim1.CR2, kTim1.CR2_MMS2(kMms2Oc4Ref));
  mmio::write(kTim1.CCER, kTim1.CCER_CC1E.set() | kTim1.CCER_CC2E.set() | kTim1.CCER_CC3E.set());
  // Break input from nFAULT (active low, filtered). The PH/EN bridges insert
  // their own dead time, so the dead-time generator stays at zero. Off-state
  // selection keeps the outputs driven low (EN low) while MOE is cleared.
  mmio::write(kTim1.AF1, kTim1.AF1_BKINE.set());  // BKINP = 0: BKP alone sets the polarity
  mmio::write(kTim1.BDTR, kTim1.BDTR_DTG(0) | kTim1.BDTR_OSSI.set() | kTim1.BDTR_OSSR.set() |
                              kTim1.BDTR_BKE.set() | kTim1.BDTR_BKP(0) | kTim1.BDTR_BKF(kBreakFilterN8));
  mmio::write(kTim1.EGR, kTim1.EGR_UG.set());  // load PSC, ARR, RCR and the preloaded compares
  mmio::write(kTim1.SR, 0);
  mmio::write(kTim1.CR1_CEN, 1);
  mode_ = hal::BridgeMode::coast;
  enabled_ = false;
  apply_sleep_line();
}

void DriveStage::set_duties(const std::array<float, 3>& duty) {
  if (mode_ != hal::BridgeMode::drive) {
    return;
  }
  static constexpr Signal kDirection[3] = {Signal::direction_1, Signal::direction_2, Signal::direction_3};
  const Register* compare[3] = {&kTim1.CCR1, &kTim1.CCR2, &kTim1.CCR3};
  for (std::size_t wheel = 0; wheel < 3; ++wheel) {
    set_output(kDirection[wheel], duty[wheel] < 0.0F);
    mmio::write(*compare[wheel], duty_to_compare(duty[wheel], kPwmArr));
  }
}

void DriveStage::set_mode(hal::BridgeMode mode) {
  mode_ = mode;
  if (mode != hal::BridgeMode::drive) {
    mmio::write(kTim1.CCR1, 0);
    mmio::write(kTim1.CCR2, 0);
    mmio::write(kTim1.CCR3, 0);
  }
  apply_sleep_line();
}

void DriveStage::set_enable(bool enabled) {
  enabled_ = enabled;
  apply_sleep_line();
}

bool DriveStage::fault_asserted() const {
  // nFAULT low now, or a break latched since the outputs were last enabled.
  const bool outputs_should_run = enabled_ && mode_ != hal::BridgeMode::coast;
  return !input_high(Signal::driver_fault_n) || (outputs_should_run && !is_set(kTim1.BDTR_MOE));
}

void DriveStage::apply_sleep_line() {
  const bool awake = enabled_ && mode_ != hal::BridgeMode::coast;
  if (awake) {
    mmio::write(kTim1.SR, ~kTim1.SR_BIF.set());  // rc_w0
    mmio::write(kTim1.BDTR_MOE, 1);  // re-arms the outputs after a break (refused while nFAULT is low)
  } else {
    mmio::write(kTim1.BDTR_MOE, 0);
  }
  set_output(Signal::driver_enable, awake);
}

// ---- PwmTick ------------------------------------------------------------------------------

void PwmTick::start(std::uint32_t period_us, hal::TickHandler& handler) {
  // The tick is the PWM period: changing one changes the other.
  const std::uint32_t arr = centre_aligned_arr_for_period_us(kTimerClockHz, period_us);
  handler_ = &handler;
  period_us_ = period_us;
  g_tick = this;
  mmio::write(kTim1.ARR, arr > 0xFFFFU ? 0xFFFFU : arr);
  mmio::write(kTim1.SR, ~kTim1.SR_UIF.set());
  mmio::write(kTim1.DIER_UIE, 1);
  cortex_m::enable_irq(kTim1UpIrq, kTickIrqPriority);
}

void PwmTick::stop() {
  mmio::write(kTim1.DIER_UIE, 0);
  cortex_m::disable_irq(kTim1UpIrq);
  handler_ = nullptr;
}

void PwmTick::on_interrupt() {
  mmio::write(kTim1.SR, ~kTim1.SR_UIF.set());  // rc_w0: writing 0 clears, 1 leaves the others
  if (handler_ != nullptr) {
    handler_->on_tick();
  }
}

// ---- EncoderTimers --------------------------------------------------------------------

namespace {
void init_encoder_timer(const GeneralTimer& timer) {
  mmio::write(timer.CR1, 0);
  mmio::write(timer.SMCR, timer.SMCR_SMS(0b011));  // encoder mode 3: both edges of both inputs, x4
  mmio::write(timer.CCMR1, timer.CCMR1_CC1S(0b01) | timer.CCMR1_IC1F(0b0011) | timer.CCMR1_CC2S(0b01) |
                               timer.CCMR1_IC2F(0b0011));  // TI1/TI2, 8-sample filter at fCK_INT
  mmio::write(timer.CCER, timer.CCER_CC1E.set() | timer.CCER_CC2E.set());  // non-inverted
  mmio::write(timer.PSC, 0);
  mmio::write(timer.ARR, 0xFFFFU);  // TIM2 is 32-bit: wrap at 16 bits like the others
  mmio::write(timer.EGR, timer.EGR_UG.set());
  mmio::write(timer.CR1_CEN, 1);
}
}  // namespace

void EncoderTimers::init() {
  mmio::write(kRcc.APB1ENR1, mmio::read(kRcc.APB1ENR1) | kRcc.APB1ENR1_TIM2EN.set() |
                                 kRcc.APB1ENR1_TIM3EN.set() | kRcc.APB1ENR1_TIM4EN.set());
  (void)mmio::read(kRcc.APB1ENR1);
  init_encoder_timer(kTim2);
  init_encoder_timer(kTim3);
  init_encoder_timer(kTim4);
}

std::array<std::uint16_t, 3> EncoderTimers::counts() const {
  return {static_cast<std::uint16_t>(mmio::read(kTim2.CNT)),
          static_cast<std::uint16_t>(mmio::read(kTim3.CNT)),
          static_cast<std::uint16_t>(mmio::read(kTim4.CNT))};
}

// ---- CurrentSense ---------------------------------------------------------------------------

bool CurrentSense::init() {
  mmio::write(kRcc.CCIPR_ADC12SEL, 0b00);  // no asynchronous kernel clock: CKMODE below uses HCLK
  mmio::write(kRcc.AHB2ENR_ADC12EN, 1);
  (void)mmio::read(kRcc.AHB2ENR);
  mmio::write(kAdc12Common.CCR, kAdc12Common.CCR_CKMODE(0b10));  // HCLK/2 = 85 MHz, synchronous to TIM1

  mmio::write(kAdc1.CR, 0);  // DEEPPWD = 0
  mmio::write(kAdc1.CR, kAdc1.CR_ADVREGEN.set());
  delay_cycles(170 * 25);                                                 // t_ADCVREG_STUP = 20 us
  mmio::write(kAdc1.CR, kAdc1.CR_ADVREGEN.set() | kAdc1.CR_ADCAL.set());  // single-ended calibration
  if (!wait_for(kAdc1.CR_ADCAL, 0, kReadyPolls)) {
    return false;
  }
  delay_cycles(16);
  mmio::write(kAdc1.ISR, kAdc1.ISR_ADRDY.set());  // rc_w1
  mmio::write(kAdc1.CR, kAdc1.CR_ADVREGEN.set() | kAdc1.CR_ADEN.set());
  if (!wait_for(kAdc1.ISR_ADRDY, 1, kReadyPolls)) {
    return false;
  }

  const Signal inputs[4] = {Signal::current_1, Signal::current_2, Signal::current_3, Signal::bus_voltage};
  for (Signal input : inputs) {
    mmio::write(adc_sample_time(kAdc1, pin_of(input).adc_channel), kAdcSampleTime24_5Cycles);
  }
  mmio::write(
      kAdc1.JSQR,
      kAdc1.JSQR_JL(3) | kAdc1.JSQR_JEXTSEL(kJextselTim1Trgo2) | kAdc1.JSQR_JEXTEN(kJextenRisingEdge) |
          kAdc1.JSQR_JSQ1(pin_of(inputs[0]).adc_channel) | kAdc1.JSQR_JSQ2(pin_of(inputs[1]).adc_channel) |
          kAdc1.JSQR_JSQ3(pin_of(inputs[2]).adc_channel) | kAdc1.JSQR_JSQ4(pin_of(inputs[3]).adc_channel));
  mmio::write(kAdc1.CR_JADSTART, 1);  // convert on every trigger from now on
  return true;
}

hal::AnalogSample CurrentSense::latest() const {
  hal::AnalogSample sample;
  sample.motor_current_a = {motor_current_a(mmio::read(kAdc1.JDR1_JDATA1)),
                            motor_current_a(mmio::read(kAdc1.JDR2_JDATA2)),
                            motor_current_a(mmio::read(kAdc1.JDR3_JDATA3))};
  sample.bus_voltage_v = bus_voltage_v(mmio::read(kAdc1.JDR4_JDATA4));
  sample.current_sensing_available = true;
  return sample;
}

// ---- Fdcan1 ------------------------------------------------------------------------------------

bool Fdcan1::init(ClockSource clock) {
  const bool from_hse = clock == ClockSource::hse_pll;
  mmio::write(kRcc.CCIPR_FDCANSEL, from_hse ? kFdcanKernelHse : kFdcanKernelPclk1);
  mmio::write(kRcc.APB1ENR1_FDCANEN, 1);
  (void)mmio::read(kRcc.APB1ENR1);
  if (!enter_can_configuration()) {
    return false;
  }
  mmio::write(kFdcan1.CCCR, mmio::read(kFdcan1.CCCR) &
                                ~(kFdcan1.CCCR_FDOE.mask() | kFdcan1.CCCR_BRSE.mask()));  // classic CAN
  mmio::write(kFdcan1.CKDIV_PDIV, 0);
  const CanBitTiming timing = from_hse ? kCanTiming : kCanTimingPclk;
  mmio::write(kFdcan1.NBTP, kFdcan1.NBTP_NSJW(timing.sync_jump_tq - 1U) |
                                kFdcan1.NBTP_NBRP(timing.prescaler - 1U) |
                                kFdcan1.NBTP_NTSEG1(timing.segment1_tq - 1U) |
                                kFdcan1.NBTP_NTSEG2(timing.segment2_tq - 1U));
  mmio::write(kFdcan1.TXBC_TFQM, 0);  // Tx FIFO: frames leave in the order sent
  for (std::uintptr_t offset = 0; offset < FdcanMessageRam::kInstanceSize; offset += 4U) {
    *message_ram(offset) = 0;
  }
  // Until set_filters(): accept every standard data frame, reject extended and remote frames.
  mmio::write(kFdcan1.RXGFC, kFdcan1.RXGFC_ANFS(0) | kFdcan1.RXGFC_ANFE(2) | kFdcan1.RXGFC_RRFS.set() |
                                 kFdcan1.RXGFC_RRFE.set() | kFdcan1.RXGFC_LSS(0) | kFdcan1.RXGFC_LSE(0));
  mmio::write(kFdcan1.IR, 0xFFFFFFFFU);
  leave_can_configuration();
  return true;
}

bool Fdcan1::set_filters(const hal::CanFilter* filters, std::size_t count) {
  if (count > FdcanMessageRam::kStandardFilterCount || (count > 0 && filters == nullptr)) {
    return false;
  }
  if (!enter_can_configuration()) {
    return false;
  }
  for (std::size_t i = 0; i < count; ++i) {
    *message_ram(FdcanMessageRam::kStandardFilters + 4U * i) = standard_filter_element(filters[i]);
  }
  // No filters: accept all standard frames; otherwise reject what no filter matches.
  mmio::write(kFdcan1.RXGFC, kFdcan1.RXGFC_ANFS(count == 0 ? 0U : 2U) | kFdcan1.RXGFC_ANFE(2) |
                                 kFdcan1.RXGFC_RRFS.set() | kFdcan1.RXGFC_RRFE.set() |
                                 kFdcan1.RXGFC_LSS(static_cast<std::uint32_t>(count)) | kFdcan1.RXGFC_LSE(0));
  leave_can_configuration();
  return true;
}

bool Fdcan1::send(const hal::CanFrame& frame) {
  if (state() == hal::CanBusState::bus_off || frame.length > 8 || is_set(kFdcan1.TXFQS_TFQF)) {
    return false;
  }
  const std::uint32_t index = mmio::read(kFdcan1.TXFQS_TFQPI);
  volatile std::uint32_t* element =
      message_ram(FdcanMessageRam::kTxBuffers + index * FdcanMessageRam::kElementBytes);
  std::uint32_t words[2] = {0, 0};
  std::memcpy(words, frame.data.data(), 8);
  element[0] = static_cast<std::uint32_t>(frame.id & 0x7FFU) << 18U;  // XTD = 0, RTR = 0
  element[1] = static_cast<std::uint32_t>(frame.length) << 16U;       // DLC; FDF = BRS = 0
  element[2] = words[0];
  element[3] = words[1];
  mmio::write(kFdcan1.TXBAR, kFdcan1.TXBAR_AR.mask() & (1U << index));
  return true;
}

bool Fdcan1::receive(hal::CanFrame& frame) {
  if (mmio::read(kFdcan1.RXF0S_F0FL) == 0) {
    return false;
  }
  const std::uint32_t index = mmio::read(kFdcan1.RXF0S_F0GI);
  const volatile std::uint32_t* element =
      message_ram(FdcanMessageRam::kRxFifo0 + index * FdcanMessageRam::kElementBytes);
  const std::uint32_t r0 = element[0];
  const std::uint32_t r1 = element[1];
  const std::uint32_t words[2] = {element[2], element[3]};
  mmio::write(kFdcan1.RXF0A, index);
  frame.id = static_cast<std::uint16_t>((r0 >> 18U) & 0x7FFU);
  const std::uint32_t dlc = (r1 >> 16U) & 0xFU;
  frame.length = static_cast<std::uint8_t>(dlc > 8U ? 8U : dlc);  // classic CAN: DLC 9-15 mean 8 bytes
  std::memcpy(frame.data.data(), words, 8);
  return true;
}

hal::CanBusState Fdcan1::state() const {
  const std::uint32_t status = mmio::read(kFdcan1.PSR);
  if ((status & kFdcan1.PSR_BO.mask()) != 0U) {
    return hal::CanBusState::bus_off;
  }
  return (status & kFdcan1.PSR_EP.mask()) != 0U ? hal::CanBusState::error_passive
                                                : hal::CanBusState::error_active;
}

hal::CanErrorCounters Fdcan1::error_counters() const {
  const std::uint32_t counters = mmio::read(kFdcan1.ECR);
  return {static_cast<std::uint16_t>(kFdcan1.ECR_TEC.extract(counters)),
          static_cast<std::uint16_t>(kFdcan1.ECR_REC.extract(counters))};
}

void Fdcan1::request_recovery() {
  // Bus-off sets INIT; clearing it starts the 128 x 11 recessive-bit recovery.
  if (is_set(kFdcan1.CCCR_INIT)) {
    leave_can_configuration();
  }
}

// ---- IndependentWatchdog -----------------------------------------------------------------------------

void IndependentWatchdog::capture_reset_cause() {
  caused_last_reset_ = is_set(kRcc.CSR_IWDGRSTF);
  mmio::write(kRcc.CSR_RMVF, 1);  // clear the reset flags for the next boot
}

void IndependentWatchdog::start(std::uint32_t timeout_ms) {
  const WatchdogSettings settings = watchdog_settings(timeout_ms);
  mmio::write(kIwdg.KR, kIwdgKeyStart);  // starts the LSI too
  mmio::write(kIwdg.KR, kIwdgKeyUnlock);
  mmio::write(kIwdg.PR, settings.prescaler_code);
  mmio::write(kIwdg.RLR, settings.reload);
  (void)wait_for(kIwdg.SR_PVU, 0, kReadyPolls);
  (void)wait_for(kIwdg.SR_RVU, 0, kReadyPolls);
  mmio::write(kIwdg.KR, kIwdgKeyReload);
}

void IndependentWatchdog::kick() {
  mmio::write(kIwdg.KR, kIwdgKeyReload);
}

// ---- ParameterFlash --------------------------------------------------------------------------------------

namespace {
constexpr std::uint32_t kFlashErrors =
    kFlash.SR_OPERR.set() | kFlash.SR_PROGERR.set() | kFlash.SR_WRPERR.set() | kFlash.SR_PGAERR.set() |
    kFlash.SR_SIZERR.set() | kFlash.SR_PGSERR.set() | kFlash.SR_MISSERR.set() | kFlash.SR_FASTERR.set();
constexpr std::uint32_t kFlashOperationPolls = 10'000'000;  // page erase: 22 ms max (DS12288)

bool unlock_flash() {
  if (!is_set(kFlash.CR_LOCK)) {
    return true;
  }
  mmio::write(kFlash.KEYR, kFlashKey1);
  mmio::write(kFlash.KEYR, kFlashKey2);
  return !is_set(kFlash.CR_LOCK);
}

bool finish_flash_operation() {
  const bool done = wait_for(kFlash.SR_BSY, 0, kFlashOperationPolls);
  const std::uint32_t status = mmio::read(kFlash.SR);
  mmio::write(kFlash.SR, status & (kFlashErrors | kFlash.SR_EOP.set()));  // rc_w1
  return done && (status & kFlashErrors) == 0U;
}

void lock_flash() {
  mmio::write(kFlash.CR, kFlash.CR_LOCK.set());
}

// After erasing or programming, so that reads see the new contents.
void flush_data_cache() {
  mmio::write(kFlash.ACR_DCEN, 0);
  mmio::write(kFlash.ACR_DCRST, 1);  // only while DCEN = 0 (RM0440 3.3.4)
  mmio::write(kFlash.ACR_DCRST, 0);
  mmio::write(kFlash.ACR_DCEN, 1);
}

FlashReadErrors g_flash_read_errors;

bool parameter_pages_available(std::size_t page) {
  return page < hal::FlashPages::kPageCount && is_set(kFlash.OPTR_DBANK);
}
}  // namespace

std::size_t ParameterFlash::page_size() const {
  return kFlashPageBytes;
}

bool ParameterFlash::erase(std::size_t page) {
  writer_.discard(page);
  if (!parameter_pages_available(page) || !unlock_flash()) {
    return false;
  }
  (void)wait_for(kFlash.SR_BSY, 0, kFlashOperationPolls);
  mmio::write(kFlash.SR, kFlashErrors | kFlash.SR_EOP.set());
  mmio::write(kFlash.CR, kFlash.CR_PER.set() | kFlash.CR_BKER.set() |
                             kFlash.CR_PNB(kParameterFirstPage + static_cast<std::uint32_t>(page)));
  mmio::write(kFlash.CR, mmio::read(kFlash.CR) | kFlash.CR_START.set());
  const bool ok = finish_flash_operation();
  lock_flash();
  flush_data_cache();
  return ok;
}

bool ParameterFlash::program_double_word(std::size_t page, std::size_t offset, const std::uint8_t* bytes) {
  if (!parameter_pages_available(page) || offset % 8U != 0U || offset + 8U > kFlashPageBytes ||
      !unlock_flash()) {
    return false;
  }
  (void)wait_for(kFlash.SR_BSY, 0, kFlashOperationPolls);
  mmio::write(kFlash.SR, kFlashErrors | kFlash.SR_EOP.set());
  mmio::write(kFlash.CR, kFlash.CR_PG.set());
  std::uint32_t words[2];
  std::memcpy(words, bytes, sizeof words);
  auto* target = reinterpret_cast<volatile std::uint32_t*>(
      parameter_page_address(static_cast<std::uint32_t>(page)) + offset);
  target[0] = words[0];  // low word first; writing the high word starts programming
  target[1] = words[1];
  const bool ok = finish_flash_operation();
  mmio::write(kFlash.CR, 0);
  lock_flash();
  flush_data_cache();
  return ok;
}

bool ParameterFlash::write(std::size_t page, std::size_t offset, const std::uint8_t* bytes,
                           std::size_t count) {
  if (!parameter_pages_available(page) || offset + count > kFlashPageBytes ||
      (count > 0 && bytes == nullptr)) {
    return false;
  }
  return writer_.write(page, offset, bytes, count);
}

bool ParameterFlash::read(std::size_t page, std::size_t offset, std::uint8_t* bytes,
                          std::size_t count) const {
  if (page >= kPageCount || offset + count > kFlashPageBytes || (count > 0 && bytes == nullptr)) {
    return false;
  }
  std::memcpy(
      bytes, reinterpret_cast<const void*>(parameter_page_address(static_cast<std::uint32_t>(page)) + offset),
      count);
  asm volatile("dsb\n isb" ::: "memory");  // the NMI of a double ECC error is taken before the check
  if (g_flash_read_errors.take(page, offset, count)) {
    return false;  // a double word torn by a power cut: the store uses the other page
  }
  writer_.overlay(page, offset, bytes, count);
  return true;
}

// ---- CycleClock
// ----------------------------------------------------------------------------------------------

void CycleClock::init() {
  mmio::write(cortex_m::kScb.DEMCR_TRCENA, 1);
  mmio::write(cortex_m::kDwt.CYCCNT, 0);
  mmio::write(cortex_m::kDwt.CTRL_CYCCNTENA, 1);
}

std::uint32_t CycleClock::cycle_count() const {
  return mmio::read(cortex_m::kDwt.CYCCNT);
}

std::uint64_t CycleClock::now_us() const {
  const cortex_m::InterruptLock lock;
  const std::uint32_t low = mmio::read(cortex_m::kDwt.CYCCNT);
  if (low < last_low_) {
    cycles_high_ += 1ULL << 32U;  // wraps every 25 s; called every tick, so never missed
  }
  last_low_ = low;
  return (cycles_high_ + low) / (kSysclkHz / 1'000'000U);
}

// ---- VcpConsole
// -------------------------------------------------------------------------------------------------

void VcpConsole::init() {
  mmio::write(kRcc.CCIPR_LPUART1SEL, 0b00);  // PCLK1
  mmio::write(kRcc.APB1ENR2_LPUART1EN, 1);
  (void)mmio::read(kRcc.APB1ENR2);
  mmio::write(kLpuart1.BRR, lpuart_brr(kSysclkHz, kConsoleBaud));
  mmio::write(kLpuart1.CR1, kLpuart1.CR1_TE.set() | kLpuart1.CR1_UE.set());
}

void VcpConsole::write(const char* text, std::size_t length) {
  for (std::size_t i = 0; i < length; ++i) {
    if (text[i] == '\n') {
      (void)wait_for(kLpuart1.ISR_TXE, 1, kReadyPolls);
      mmio::write(kLpuart1.TDR, '\r');
    }
    (void)wait_for(kLpuart1.ISR_TXE, 1, kReadyPolls);
    mmio::write(kLpuart1.TDR, static_cast<std::uint8_t>(text[i]));
  }
}

void StatusLed::set(bool on) {
  set_output(Signal::status_led, on);
}

// ---- the board
// -------------------------------------------------------------------------------------------------------

namespace {
DriveStage g_drive_stage;
PwmTick g_pwm_tick;
EncoderTimers g_encoders;
CurrentSense g_current_sense;
Fdcan1 g_can;
IndependentWatchdog g_watchdog;
ParameterFlash g_flash;
CycleClock g_cycle_clock;
VcpConsole g_console;
StatusLed g_led;
hal::Board g_board{g_drive_stage, g_encoders, g_current_sense, g_can,         g_cycle_clock,
                   g_pwm_tick,    g_watchdog, g_flash,         g_drive_stage, g_console};
}  // namespace

InitReport init() {
  g_watchdog.capture_reset_cause();
  g_clock_source = init_clock_tree();
  g_cycle_clock.init();
  init_pins();
  g_console.init();
  g_drive_stage.init();
  g_encoders.init();
  InitReport report;
  report.clock = g_clock_source;
  report.adc_ready = g_current_sense.init();
  report.can_ready = g_can.init(g_clock_source);
  return report;
}

ClockSource clock_source() {
  return g_clock_source;
}
hal::Board& board() {
  return g_board;
}
DriveStage& drive_stage() {
  return g_drive_stage;
}
StatusLed& status_led() {
  return g_led;
}
VcpConsole& console() {
  return g_console;
}
CycleClock& clock() {
  return g_cycle_clock;
}

// A double ECC error in the parameter pages fails the read that caused it
// (flash_ecc.hpp). Anything else stops the bridges and waits for the
// watchdog's reset.
void on_nmi() {
  const std::uint32_t eccr = mmio::read(kFlash.ECCR);
  if (g_flash_read_errors.on_nmi(eccr)) {
    mmio::write(kFlash.ECCR, kFlash.ECCR_ECCD.set() | kFlash.ECCR_ECCD2.set());  // rc_w1; ECCCIE stays 0
    return;
  }
  g_drive_stage.set_enable(false);
  g_drive_stage.set_mode(hal::BridgeMode::coast);
  for (;;) {
  }
}

void exit(int status) {
  g_drive_stage.set_enable(false);
  g_drive_stage.set_mode(hal::BridgeMode::coast);
  g_led.set(status != 0);
  for (;;) {
    asm volatile("wfi");
  }
}

}  // namespace kiwi::board

extern "C" void NMI_Handler() {
  kiwi::board::on_nmi();
}

extern "C" void TIM1_UP_TIM16_IRQHandler() {
  if (kiwi::board::g_tick != nullptr) {
    kiwi::board::g_tick->on_interrupt();
  }
}

extern "C" void kiwi_board_exit(int status) {
  kiwi::board::exit(status);
}
