// The board model's and the simulated board's contracts at construction.

#include "src/board_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "plant/physical_parameters.hpp"
#include "plant/reference_plant.hpp"
#include "src/simulated_board.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

struct Rig {
  Rig() : plant(DeriveLumpedConstants(PhysicalParameters{})) { plant.Reset(State::Zero()); }
  ReferencePlant plant;
  EncoderPair encoders{QuadratureEncoder(4096, 0.03), QuadratureEncoder(4096)};
};

TEST(BoardModel, ContractsAtConstruction) {
  Rig rig;
  BoardModelOptions o;
  o.sample_s = 0.0;
  EXPECT_CONTRACT_VIOLATION(BoardModel(rig.plant, rig.encoders, o), "BoardModel: sample 0 s");
  o = BoardModelOptions{};
  o.watchdog_timeout_s = NAN;
  EXPECT_CONTRACT_VIOLATION(BoardModel(rig.plant, rig.encoders, o), "watchdog nan s");
  o = BoardModelOptions{};
  o.sensor_noise_theta_counts = -1.0;
  EXPECT_CONTRACT_VIOLATION(BoardModel(rig.plant, rig.encoders, o), "sensor noise 0 and -1 counts");
  EXPECT_NO_THROW(BoardModel(rig.plant, rig.encoders, BoardModelOptions{}));
}

TEST(SimulatedBoard, ContractsAtConstruction) {
  Rig rig;
  LoopOptions o;
  o.duration_s = INFINITY;
  EXPECT_CONTRACT_VIOLATION(SimulatedBoard(rig.plant, rig.encoders, 0.025, o), "SimulatedBoard: duration inf s");
  o.duration_s = 1.0;
  EXPECT_CONTRACT_VIOLATION(SimulatedBoard(rig.plant, rig.encoders, -0.025, o), "BoardModel: sample -0.025 s");
  o.link.downlink.loss_probability = -0.5;
  EXPECT_CONTRACT_VIOLATION(SimulatedBoard(rig.plant, rig.encoders, 0.025, o), "SimulatedLink: the downlink's loss -0.5");
}

}  // namespace
}  // namespace nmpc
