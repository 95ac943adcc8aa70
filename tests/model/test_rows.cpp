// Rows per joint type (DESIGN.md §3, the paper's Table 1) and their names.
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace loopsim {
namespace {

TEST(Rows, PerJointTypeAsInTheDesignTable) {
  EXPECT_EQ(constraint_rows(JointType::Spherical), 3);
  EXPECT_EQ(constraint_rows(JointType::Universal), 4);
  EXPECT_EQ(constraint_rows(JointType::Revolute), 5);
  EXPECT_EQ(constraint_rows(JointType::Continuous), 5);
  EXPECT_EQ(constraint_rows(JointType::Cylindrical), 4);
  EXPECT_EQ(constraint_rows(JointType::Prismatic), 5);
  EXPECT_EQ(constraint_rows(JointType::Fixed), 6);
  EXPECT_EQ(constraint_rows(JointType::Distance), 1);
  EXPECT_EQ(constraint_rows(JointType::Planar), 3);
  EXPECT_EQ(constraint_rows(JointType::Floating), 0);
  EXPECT_EQ(*joint_type_from_string("ball"), JointType::Spherical);
  EXPECT_FALSE(joint_type_from_string("hinge").has_value());
}

TEST(Rows, LabelsNameTheJointAndTheEquation) {
  const Model m = test::build(test::robot(
      "  <link name=\"base\"/>\n" + test::massive_link("a") + test::massive_link("b") +
      R"(  <joint name="ja" type="continuous"><parent link="base"/><child link="a"/></joint>
  <joint name="jb" type="floating"><parent link="base"/><child link="b"/></joint>
  <loop name="strut" type="universal"><predecessor link="a"/><successor link="b"/><axis xyz="0 0 1"/><axis2 xyz="1 0 0"/></loop>
)"));
  ASSERT_EQ(m.ncn(), 9);
  EXPECT_EQ(m.row_labels[0], "joint 'ja' row 'point.x'");
  EXPECT_EQ(m.row_labels[3], "joint 'ja' row 'f_p·h_s'");
  EXPECT_EQ(m.row_labels[5], "loop 'strut' row 'point.x'");
  EXPECT_EQ(m.row_labels[8], "loop 'strut' row 'axis_p·axis2_s'");
  EXPECT_EQ(m.joints[2].first_row, 5);
  EXPECT_EQ(m.joints[2].rows, 4);
  // Row 0 touches only body a (the other side is ground); the loop rows touch a and b.
  EXPECT_EQ(m.row_ptr[1] - m.row_ptr[0], 1);
  EXPECT_EQ(m.row_ptr[6] - m.row_ptr[5], 2);
}

}  // namespace
}  // namespace loopsim
