// The names the application tests use unqualified: CppUTest's TEST bodies
// stand at file scope, so the names are brought there once, here.
#pragma once

#include "app_test_support.hpp"

using kiwi::fakes::FakeController;
using kiwi::fakes::FakeGainSetController;
using kiwi::hal::BridgeMode;
using kiwi::test::AppHarness;
using kiwi::test::DriveState;
using kiwi::test::ParameterIndex;
using kiwi::test::StateCommandCode;
using kiwi::test::Vector3f;
namespace protocol = kiwi::protocol;
namespace fault = kiwi::protocol::fault;
using Operation = kiwi::protocol::ParameterOperation;
using Status = kiwi::protocol::ParameterStatus;
using kiwi::test::check_outputs_off;
using namespace kiwi::test::ticks;
