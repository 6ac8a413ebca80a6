// What the emulated boards (QEMU netduinoplus2, mps2-an385) share: the console
// and the exit status over semihosting. main()'s return value becomes QEMU's
// exit status (startup.c calls kiwi_board_exit, defined with these).
#pragma once

#include <cstddef>

#include "kiwi/hal/console.hpp"

namespace kiwi::board {

class SemihostingConsole final : public hal::Console {
 public:
  void write(const char* text, std::size_t length) override;
};

SemihostingConsole& console();
[[noreturn]] void exit(int status);

}  // namespace kiwi::board
