#include "semihosting_board.hpp"

#include "semihosting.hpp"

namespace kiwi::board {
namespace {

SemihostingConsole g_console;

}  // namespace

void SemihostingConsole::write(const char* text, std::size_t length) {
  cortex_m::semihosting::write(text, length);
}

SemihostingConsole& console() {
  return g_console;
}

void exit(int status) {
  cortex_m::semihosting::exit(status);
}

}  // namespace kiwi::board

extern "C" void kiwi_board_exit(int status) {
  kiwi::board::exit(status);
}
