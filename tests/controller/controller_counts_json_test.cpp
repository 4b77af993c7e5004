// The controller's "counts" event (controller/controller_node.hpp, counts_json): every count by its
// key, with the transport's wrong-type count beside the node's.
#include <gtest/gtest.h>

#include "controller/controller_node.hpp"

namespace hddservo::controller {
namespace {

TEST(ControllerCountsJson, EveryCountIsWrittenUnderItsOwnKey) {
  ControllerNodeCounts c;
  c.answered = 1;
  c.superseded = 2;
  c.missing_references = 3;
  c.late = 4;
  c.position_wrong_sender = 5;
  c.position_not_finite = 6;
  c.position_out_of_run = 7;
  c.position_old = 8;
  c.position_future = 9;
  c.position_implausible = 10;
  c.position_bad_key = 11;
  c.reference_bad_key = 12;
  c.reference_wrong_sender = 13;
  c.reference_not_finite = 14;
  c.reference_out_of_run = 15;
  c.reference_bad_range = 16;
  c.bad_inputs = 99;  // not one of the event's counts
  EXPECT_EQ(
      counts_json(c, 17),
      R"({"answered":1,"late":4,"missing_references":3,"position_bad_key":11,"position_future":9,)"
      R"("position_implausible":10,"position_not_finite":6,"position_old":8,"position_out_of_run":7,)"
      R"("position_wrong_sender":5,"reference_bad_key":12,"reference_bad_range":16,"reference_not_finite":14,)"
      R"("reference_out_of_run":15,"reference_wrong_sender":13,"superseded":2,"wrong_type":17})");
}

}  // namespace
}  // namespace hddservo::controller
