// STM32G474 peripheral registers used by the Nucleo-G474RE drivers, as
// constexpr data (RM0440 rev 7). One layout per peripheral type; every entry
// is checked against ST's STM32G474.svd by host_tests/boards (names below are
// the SVD's: its prefix, e.g. "RCC_", plus the member name).
#pragma once

#include <cstdint>

#include "kiwi/board/mmio.hpp"

namespace kiwi::board::g474 {

using mmio::Field;
using mmio::Register;

// ---- RCC: clocks, resets, reset cause ----------------------------------------
#define KIWI_G474_RCC(REG, FIELD)  \
  REG(CR, 0x00)                    \
  FIELD(CR, HSION, 8, 1)           \
  FIELD(CR, HSIRDY, 10, 1)         \
  FIELD(CR, HSEON, 16, 1)          \
  FIELD(CR, HSERDY, 17, 1)         \
  FIELD(CR, HSEBYP, 18, 1)         \
  FIELD(CR, PLLON, 24, 1)          \
  FIELD(CR, PLLRDY, 25, 1)         \
  REG(CFGR, 0x08)                  \
  FIELD(CFGR, SW, 0, 2)            \
  FIELD(CFGR, SWS, 2, 2)           \
  FIELD(CFGR, HPRE, 4, 4)          \
  FIELD(CFGR, PPRE1, 8, 3)         \
  FIELD(CFGR, PPRE2, 11, 3)        \
  REG(PLLCFGR, 0x0C)               \
  FIELD(PLLCFGR, PLLSRC, 0, 2)     \
  FIELD(PLLCFGR, PLLM, 4, 4)       \
  FIELD(PLLCFGR, PLLN, 8, 7)       \
  FIELD(PLLCFGR, PLLREN, 24, 1)    \
  FIELD(PLLCFGR, PLLR, 25, 2)      \
  REG(AHB2ENR, 0x4C)               \
  FIELD(AHB2ENR, GPIOAEN, 0, 1)    \
  FIELD(AHB2ENR, GPIOBEN, 1, 1)    \
  FIELD(AHB2ENR, GPIOCEN, 2, 1)    \
  FIELD(AHB2ENR, ADC12EN, 13, 1)   \
  REG(APB1ENR1, 0x58)              \
  FIELD(APB1ENR1, TIM2EN, 0, 1)    \
  FIELD(APB1ENR1, TIM3EN, 1, 1)    \
  FIELD(APB1ENR1, TIM4EN, 2, 1)    \
  FIELD(APB1ENR1, FDCANEN, 25, 1)  \
  FIELD(APB1ENR1, PWREN, 28, 1)    \
  REG(APB1ENR2, 0x5C)              \
  FIELD(APB1ENR2, LPUART1EN, 0, 1) \
  REG(APB2ENR, 0x60)               \
  FIELD(APB2ENR, TIM1EN, 11, 1)    \
  REG(CCIPR, 0x88)                 \
  FIELD(CCIPR, LPUART1SEL, 10, 2)  \
  FIELD(CCIPR, FDCANSEL, 24, 2)    \
  FIELD(CCIPR, ADC12SEL, 28, 2)    \
  REG(CSR, 0x94)                   \
  FIELD(CSR, LSION, 0, 1)          \
  FIELD(CSR, LSIRDY, 1, 1)         \
  FIELD(CSR, RMVF, 23, 1)          \
  FIELD(CSR, IWDGRSTF, 29, 1)
KIWI_MMIO_LAYOUT(Rcc, KIWI_G474_RCC);

// ---- FLASH: wait states, page erase, double-word programming -----------------
#define KIWI_G474_FLASH(REG, FIELD) \
  REG(ACR, 0x00)                    \
  FIELD(ACR, LATENCY, 0, 4)         \
  FIELD(ACR, PRFTEN, 8, 1)          \
  FIELD(ACR, ICEN, 9, 1)            \
  FIELD(ACR, DCEN, 10, 1)           \
  FIELD(ACR, DCRST, 12, 1)          \
  REG(KEYR, 0x08)                   \
  REG(SR, 0x10)                     \
  FIELD(SR, EOP, 0, 1)              \
  FIELD(SR, OPERR, 1, 1)            \
  FIELD(SR, PROGERR, 3, 1)          \
  FIELD(SR, WRPERR, 4, 1)           \
  FIELD(SR, PGAERR, 5, 1)           \
  FIELD(SR, SIZERR, 6, 1)           \
  FIELD(SR, PGSERR, 7, 1)           \
  FIELD(SR, MISSERR, 8, 1)          \
  FIELD(SR, FASTERR, 9, 1)          \
  FIELD(SR, BSY, 16, 1)             \
  REG(CR, 0x14)                     \
  FIELD(CR, PG, 0, 1)               \
  FIELD(CR, PER, 1, 1)              \
  FIELD(CR, PNB, 3, 7)              \
  FIELD(CR, BKER, 11, 1)            \
  FIELD(CR, START, 16, 1)           \
  FIELD(CR, LOCK, 31, 1)            \
  REG(ECCR, 0x18)                   \
  FIELD(ECCR, ADDR_ECC, 0, 19)      \
  FIELD(ECCR, BK_ECC, 21, 1)        \
  FIELD(ECCR, SYSF_ECC, 22, 1)      \
  FIELD(ECCR, ECCD2, 29, 1)         \
  FIELD(ECCR, ECCD, 31, 1)          \
  REG(OPTR, 0x20)                   \
  FIELD(OPTR, DBANK, 22, 1)
KIWI_MMIO_LAYOUT(Flash, KIWI_G474_FLASH);

// ---- PWR: voltage range 1 boost mode for 170 MHz -----------------------------
#define KIWI_G474_PWR(REG, FIELD) \
  REG(CR1, 0x00)                  \
  FIELD(CR1, VOS, 9, 2)           \
  REG(SR2, 0x14)                  \
  FIELD(SR2, VOSF, 10, 1)         \
  REG(CR5, 0x80)                  \
  FIELD(CR5, R1MODE, 8, 1)
KIWI_MMIO_LAYOUT(Pwr, KIWI_G474_PWR);

// ---- TIM1: centre-aligned PWM, ADC trigger, break input, control tick --------
#define KIWI_G474_ADVANCED_TIMER(REG, FIELD) \
  REG(CR1, 0x00)                             \
  FIELD(CR1, CEN, 0, 1)                      \
  FIELD(CR1, CMS, 5, 2)                      \
  FIELD(CR1, ARPE, 7, 1)                     \
  REG(CR2, 0x04)                             \
  FIELD(CR2, MMS2, 20, 4)                    \
  REG(DIER, 0x0C)                            \
  FIELD(DIER, UIE, 0, 1)                     \
  REG(SR, 0x10)                              \
  FIELD(SR, UIF, 0, 1)                       \
  FIELD(SR, BIF, 7, 1)                       \
  REG(EGR, 0x14)                             \
  FIELD(EGR, UG, 0, 1)                       \
  REG(CCMR1_Alternate, 0x18)                 \
  FIELD(CCMR1_Alternate, OC1PE, 3, 1)        \
  FIELD(CCMR1_Alternate, OC1M, 4, 3)         \
  FIELD(CCMR1_Alternate, OC2PE, 11, 1)       \
  FIELD(CCMR1_Alternate, OC2M, 12, 3)        \
  REG(CCMR2_Alternate, 0x1C)                 \
  FIELD(CCMR2_Alternate, OC3PE, 3, 1)        \
  FIELD(CCMR2_Alternate, OC3M, 4, 3)         \
  FIELD(CCMR2_Alternate, OC4PE, 11, 1)       \
  FIELD(CCMR2_Alternate, OC4M, 12, 3)        \
  REG(CCER, 0x20)                            \
  FIELD(CCER, CC1E, 0, 1)                    \
  FIELD(CCER, CC2E, 4, 1)                    \
  FIELD(CCER, CC3E, 8, 1)                    \
  FIELD(CCER, CC4E, 12, 1)                   \
  REG(CNT, 0x24)                             \
  REG(PSC, 0x28)                             \
  FIELD(PSC, PSC, 0, 16)                     \
  REG(ARR, 0x2C)                             \
  FIELD(ARR, ARR, 0, 20)                     \
  REG(RCR, 0x30)                             \
  FIELD(RCR, REP, 0, 16)                     \
  REG(CCR1, 0x34)                            \
  REG(CCR2, 0x38)                            \
  REG(CCR3, 0x3C)                            \
  REG(CCR4, 0x40)                            \
  REG(BDTR, 0x44)                            \
  FIELD(BDTR, DTG, 0, 8)                     \
  FIELD(BDTR, OSSI, 10, 1)                   \
  FIELD(BDTR, OSSR, 11, 1)                   \
  FIELD(BDTR, BKE, 12, 1)                    \
  FIELD(BDTR, BKP, 13, 1)                    \
  FIELD(BDTR, MOE, 15, 1)                    \
  FIELD(BDTR, BKF, 16, 4)                    \
  REG(AF1, 0x60)                             \
  FIELD(AF1, BKINE, 0, 1)                    \
  FIELD(AF1, BKINP, 9, 1)
KIWI_MMIO_LAYOUT(AdvancedTimer, KIWI_G474_ADVANCED_TIMER);

// ---- TIM2/3/4: quadrature encoder interface ----------------------------------
#define KIWI_G474_GENERAL_TIMER(REG, FIELD) \
  REG(CR1, 0x00)                            \
  FIELD(CR1, CEN, 0, 1)                     \
  REG(SMCR, 0x08)                           \
  FIELD(SMCR, SMS, 0, 3)                    \
  FIELD(SMCR, SMS_1, 16, 1)                 \
  REG(EGR, 0x14)                            \
  FIELD(EGR, UG, 0, 1)                      \
  REG(CCMR1, 0x18)                          \
  FIELD(CCMR1, CC1S, 0, 2)                  \
  FIELD(CCMR1, IC1F, 4, 4)                  \
  FIELD(CCMR1, CC2S, 8, 2)                  \
  FIELD(CCMR1, IC2F, 12, 4)                 \
  REG(CCER, 0x20)                           \
  FIELD(CCER, CC1E, 0, 1)                   \
  FIELD(CCER, CC1P, 1, 1)                   \
  FIELD(CCER, CC1NP, 3, 1)                  \
  FIELD(CCER, CC2E, 4, 1)                   \
  FIELD(CCER, CC2P, 5, 1)                   \
  FIELD(CCER, CC2NP, 7, 1)                  \
  REG(CNT, 0x24)                            \
  REG(PSC, 0x28)                            \
  REG(ARR, 0x2C)
KIWI_MMIO_LAYOUT(GeneralTimer, KIWI_G474_GENERAL_TIMER);

// ---- GPIO: per-pin fields come from the functions below ----------------------
#define KIWI_G474_GPIO(REG, FIELD) \
  REG(MODER, 0x00)                 \
  REG(OTYPER, 0x04)                \
  REG(OSPEEDR, 0x08)               \
  REG(PUPDR, 0x0C)                 \
  REG(IDR, 0x10)                   \
  REG(BSRR, 0x18)                  \
  REG(AFRL, 0x20)                  \
  REG(AFRH, 0x24)
KIWI_MMIO_LAYOUT(GpioPort, KIWI_G474_GPIO);

constexpr Field gpio_moder(const GpioPort& port, unsigned pin) {
  return mmio::repeated_field(port.MODER, "MODER", pin, 2);
}
constexpr Field gpio_otyper(const GpioPort& port, unsigned pin) {
  return mmio::repeated_field(port.OTYPER, "OT", pin, 1);
}
constexpr Field gpio_ospeedr(const GpioPort& port, unsigned pin) {
  return mmio::repeated_field(port.OSPEEDR, "OSPEEDR", pin, 2);
}
constexpr Field gpio_pupdr(const GpioPort& port, unsigned pin) {
  return mmio::repeated_field(port.PUPDR, "PUPDR", pin, 2);
}
constexpr Field gpio_idr(const GpioPort& port, unsigned pin) {
  return mmio::repeated_field(port.IDR, "IDR", pin, 1);
}
constexpr Field gpio_bsrr_set(const GpioPort& port, unsigned pin) {
  return mmio::repeated_field(port.BSRR, "BS", pin, 1);
}
constexpr Field gpio_bsrr_reset(const GpioPort& port, unsigned pin) {
  return Field{port.BSRR, "BR", static_cast<std::uint8_t>(16U + pin), 1, static_cast<std::int8_t>(pin)};
}
constexpr Field gpio_afr(const GpioPort& port, unsigned pin) {
  return pin < 8U ? mmio::repeated_field(port.AFRL, "AFRL", pin, 4)
                  : mmio::repeated_field(port.AFRH, "AFRH", pin, 4, 8);
}

// ---- ADC1 (injected group) and the ADC1/2 common block -----------------------
#define KIWI_G474_ADC(REG, FIELD) \
  REG(ISR, 0x00)                  \
  FIELD(ISR, ADRDY, 0, 1)         \
  FIELD(ISR, JEOS, 6, 1)          \
  REG(CR, 0x08)                   \
  FIELD(CR, ADEN, 0, 1)           \
  FIELD(CR, ADDIS, 1, 1)          \
  FIELD(CR, JADSTART, 3, 1)       \
  FIELD(CR, ADVREGEN, 28, 1)      \
  FIELD(CR, DEEPPWD, 29, 1)       \
  FIELD(CR, ADCALDIF, 30, 1)      \
  FIELD(CR, ADCAL, 31, 1)         \
  REG(CFGR, 0x0C)                 \
  FIELD(CFGR, JQDIS, 31, 1)       \
  REG(SMPR1, 0x14)                \
  REG(SMPR2, 0x18)                \
  REG(JSQR, 0x4C)                 \
  FIELD(JSQR, JL, 0, 2)           \
  FIELD(JSQR, JEXTSEL, 2, 5)      \
  FIELD(JSQR, JEXTEN, 7, 2)       \
  FIELD(JSQR, JSQ1, 9, 5)         \
  FIELD(JSQR, JSQ2, 15, 5)        \
  FIELD(JSQR, JSQ3, 21, 5)        \
  FIELD(JSQR, JSQ4, 27, 5)        \
  REG(JDR1, 0x80)                 \
  FIELD(JDR1, JDATA1, 0, 16)      \
  REG(JDR2, 0x84)                 \
  FIELD(JDR2, JDATA2, 0, 16)      \
  REG(JDR3, 0x88)                 \
  FIELD(JDR3, JDATA3, 0, 16)      \
  REG(JDR4, 0x8C)                 \
  FIELD(JDR4, JDATA4, 0, 16)
KIWI_MMIO_LAYOUT(Adc, KIWI_G474_ADC);

// Sampling-time field of a channel: SMPR1 holds channels 0-9, SMPR2 10-18.
constexpr Field adc_sample_time(const Adc& adc, unsigned channel) {
  return channel < 10U ? mmio::repeated_field(adc.SMPR1, "SMP", channel, 3)
                       : mmio::repeated_field(adc.SMPR2, "SMP", channel, 3, 10);
}

#define KIWI_G474_ADC_COMMON(REG, FIELD) \
  REG(CCR, 0x08)                         \
  FIELD(CCR, CKMODE, 16, 2)              \
  FIELD(CCR, PRESC, 18, 4)
KIWI_MMIO_LAYOUT(AdcCommon, KIWI_G474_ADC_COMMON);

// ---- FDCAN1 (classic CAN) -----------------------------------------------------
#define KIWI_G474_FDCAN(REG, FIELD) \
  REG(CCCR, 0x18)                   \
  FIELD(CCCR, INIT, 0, 1)           \
  FIELD(CCCR, CCE, 1, 1)            \
  FIELD(CCCR, FDOE, 8, 1)           \
  FIELD(CCCR, BRSE, 9, 1)           \
  REG(NBTP, 0x1C)                   \
  FIELD(NBTP, NTSEG2, 0, 7)         \
  FIELD(NBTP, NTSEG1, 8, 8)         \
  FIELD(NBTP, NBRP, 16, 9)          \
  FIELD(NBTP, NSJW, 25, 7)          \
  REG(ECR, 0x40)                    \
  FIELD(ECR, TEC, 0, 8)             \
  FIELD(ECR, REC, 8, 7)             \
  REG(PSR, 0x44)                    \
  FIELD(PSR, EP, 5, 1)              \
  FIELD(PSR, BO, 7, 1)              \
  REG(IR, 0x50)                     \
  REG(RXGFC, 0x80)                  \
  FIELD(RXGFC, RRFE, 0, 1)          \
  FIELD(RXGFC, RRFS, 1, 1)          \
  FIELD(RXGFC, ANFE, 2, 2)          \
  FIELD(RXGFC, ANFS, 4, 2)          \
  FIELD(RXGFC, LSS, 16, 5)          \
  FIELD(RXGFC, LSE, 24, 4)          \
  REG(RXF0S, 0x90)                  \
  FIELD(RXF0S, F0FL, 0, 4)          \
  FIELD(RXF0S, F0GI, 8, 2)          \
  REG(RXF0A, 0x94)                  \
  FIELD(RXF0A, F0AI, 0, 3)          \
  REG(TXBC, 0xC0)                   \
  FIELD(TXBC, TFQM, 24, 1)          \
  REG(TXFQS, 0xC4)                  \
  FIELD(TXFQS, TFQPI, 16, 2)        \
  FIELD(TXFQS, TFQF, 21, 1)         \
  REG(TXBAR, 0xCC)                  \
  FIELD(TXBAR, AR, 0, 3)            \
  REG(CKDIV, 0x100)                 \
  FIELD(CKDIV, PDIV, 0, 4)
KIWI_MMIO_LAYOUT(Fdcan, KIWI_G474_FDCAN);

// ---- IWDG ---------------------------------------------------------------------
#define KIWI_G474_IWDG(REG, FIELD) \
  REG(KR, 0x00)                    \
  FIELD(KR, KEY, 0, 16)            \
  REG(PR, 0x04)                    \
  FIELD(PR, PR, 0, 3)              \
  REG(RLR, 0x08)                   \
  FIELD(RLR, RL, 0, 12)            \
  REG(SR, 0x0C)                    \
  FIELD(SR, PVU, 0, 1)             \
  FIELD(SR, RVU, 1, 1)             \
  FIELD(SR, WVU, 2, 1)
KIWI_MMIO_LAYOUT(Iwdg, KIWI_G474_IWDG);

// ---- LPUART1: the ST-LINK virtual COM port console ----------------------------
#define KIWI_G474_LPUART(REG, FIELD) \
  REG(CR1, 0x00)                     \
  FIELD(CR1, UE, 0, 1)               \
  FIELD(CR1, TE, 3, 1)               \
  REG(BRR, 0x0C)                     \
  FIELD(BRR, BRR, 0, 20)             \
  REG(ISR, 0x1C)                     \
  FIELD(ISR, TC, 6, 1)               \
  FIELD(ISR, TXE, 7, 1)              \
  REG(TDR, 0x28)                     \
  FIELD(TDR, TDR, 0, 9)
KIWI_MMIO_LAYOUT(Lpuart, KIWI_G474_LPUART);

// ---- the instances on the STM32G474RE -------------------------------------------
inline constexpr Rcc kRcc{"RCC", "RCC_", 0x40021000U};
inline constexpr Flash kFlash{"FLASH", "FLASH_", 0x40022000U};
inline constexpr Pwr kPwr{"PWR", "PWR_", 0x40007000U};
inline constexpr AdvancedTimer kTim1{"TIM1", "TIM1_", 0x40012C00U};
inline constexpr GeneralTimer kTim2{"TIM2", "TIM2_", 0x40000000U};
// TIM4 is derivedFrom TIM3 in the SVD, so its registers carry the TIM3_ prefix.
inline constexpr GeneralTimer kTim3{"TIM3", "TIM3_", 0x40000400U};
inline constexpr GeneralTimer kTim4{"TIM4", "TIM3_", 0x40000800U};
inline constexpr GpioPort kGpioA{"GPIOA", "", 0x48000000U};
inline constexpr GpioPort kGpioB{"GPIOB", "", 0x48000400U};
inline constexpr GpioPort kGpioC{"GPIOC", "", 0x48000800U};
inline constexpr Adc kAdc1{"ADC1", "", 0x50000000U};
inline constexpr AdcCommon kAdc12Common{"ADC12_Common", "", 0x50000300U};
inline constexpr Fdcan kFdcan1{"FDCAN1", "FDCAN_", 0x40006400U};
inline constexpr Iwdg kIwdg{"IWDG", "", 0x40003000U};
inline constexpr Lpuart kLpuart1{"LPUART1", "", 0x40008000U};

// Calls visitor(peripheral) for every peripheral instance above.
template <class Visitor>
constexpr void for_each_peripheral(Visitor&& visitor) {
  visitor(kRcc);
  visitor(kFlash);
  visitor(kPwr);
  visitor(kTim1);
  visitor(kTim2);
  visitor(kTim3);
  visitor(kTim4);
  visitor(kGpioA);
  visitor(kGpioB);
  visitor(kGpioC);
  visitor(kAdc1);
  visitor(kAdc12Common);
  visitor(kFdcan1);
  visitor(kIwdg);
  visitor(kLpuart1);
}

// ---- FDCAN message RAM (not in the SVD: RM0440 section 44.3.3, fixed layout) ---
// Each FDCAN instance owns 0x350 bytes of SRAMCAN: 28 standard filters, 8
// extended filters, two 3-element Rx FIFOs, a 3-element Tx event FIFO and 3 Tx
// buffers, elements of 18 words (8-byte payloads use the first 4).
struct FdcanMessageRam {
  static constexpr std::uintptr_t kSramCanBase = 0x4000A400U;
  static constexpr std::uintptr_t kInstanceSize = 0x350U;
  static constexpr std::uintptr_t kStandardFilters = 0x000U;
  static constexpr std::uintptr_t kExtendedFilters = 0x070U;
  static constexpr std::uintptr_t kRxFifo0 = 0x0B0U;
  static constexpr std::uintptr_t kRxFifo1 = 0x188U;
  static constexpr std::uintptr_t kTxEventFifo = 0x260U;
  static constexpr std::uintptr_t kTxBuffers = 0x278U;
  static constexpr std::uintptr_t kElementBytes = 18U * 4U;
  static constexpr std::size_t kStandardFilterCount = 28;
  static constexpr std::size_t kFifoElements = 3;
};
static_assert(FdcanMessageRam::kExtendedFilters == FdcanMessageRam::kStandardFilterCount * 4U);
static_assert(FdcanMessageRam::kRxFifo0 == FdcanMessageRam::kExtendedFilters + 8U * 8U);
static_assert(FdcanMessageRam::kRxFifo1 == FdcanMessageRam::kRxFifo0 + 3U * FdcanMessageRam::kElementBytes);
static_assert(FdcanMessageRam::kTxEventFifo ==
              FdcanMessageRam::kRxFifo1 + 3U * FdcanMessageRam::kElementBytes);
static_assert(FdcanMessageRam::kTxBuffers == FdcanMessageRam::kTxEventFifo + 3U * 8U);
static_assert(FdcanMessageRam::kInstanceSize ==
              FdcanMessageRam::kTxBuffers + 3U * FdcanMessageRam::kElementBytes);

}  // namespace kiwi::board::g474
