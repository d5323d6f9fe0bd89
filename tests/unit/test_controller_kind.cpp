#include <doctest/doctest.h>

#include "cdnc/config.hpp"

using namespace cdnc;

TEST_CASE("each kind has its parameter count, default box and textbook gains (BASELINES.md)") {
  CHECK(parameter_count(ControllerKind::cdnc) == 17);
  CHECK(parameter_count(ControllerKind::kanayama) == 5);
  CHECK(parameter_count(ControllerKind::ramsete) == 4);
  CHECK(parameter_count(ControllerKind::mpc) == 5);
  const Config k = default_config(ControllerKind::kanayama);
  CHECK(k.controller.kind == ControllerKind::kanayama);
  CHECK(k.pso.lower == Weights{0, 0, 0, 0, 0});
  CHECK(k.pso.upper == Weights{10, 20, 10, 5, 5});
  CHECK(*controller_info(ControllerKind::kanayama).defaults == Weights{1, 4, 2, 2.5, 2.5});
  const Config r = default_config(ControllerKind::ramsete);
  CHECK(r.pso.upper == Weights{10, 1, 5, 5});
  CHECK(*controller_info(ControllerKind::ramsete).defaults == Weights{2, 0.7, 2.5, 2.5});
  CHECK_FALSE(controller_info(ControllerKind::cdnc).defaults);
  CHECK(Config{}.scorecard.settle_time == 10.0);
  for (ControllerKind kind : kControllerKinds) {
    CAPTURE(to_string(kind));
    const ControllerInfo& info = controller_info(kind);
    CHECK(info.parameters.size() == static_cast<std::size_t>(parameter_count(kind)));
    CHECK(info.units.size() == info.parameters.size());
    CHECK(info.upper.size() == info.lower.size());
    CHECK_NOTHROW(validate_for_tuning(default_config(kind)));
  }
}
