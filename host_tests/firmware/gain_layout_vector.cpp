// The uploaded gain set's layout as the firmware knows it, for kiwidrive's
// test (host_tests/python, GainLayout): the signature the drive checks
// (kGainLayoutSignature, computed at compile time), then every field of
// visit_fields() as "name size", in order.
#include <cstdio>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/firmware/gain_payload.hpp"

int main() {
  std::printf("signature %#010x\n", static_cast<unsigned>(kiwi::firmware::kGainLayoutSignature));
  kiwi::control::ControllerGains<float> gains;
  kiwi::control::visit_fields(gains, [](const char* name, const auto& field) {
    std::printf("%s %zu\n", name, kiwi::control::detail::field_size(field));
  });
  return 0;
}
