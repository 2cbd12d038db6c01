#include "viso/filter/state_block.h"

#include "viso/filter/error_state.h"

namespace viso::filter {

void PoseBlock::boxplus(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  value.R = rotation_boxplus(value.R, dx.head<3>());
  value.p += dx.segment<3>(3);
}

void ImuBlock::boxplus(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  value.R_WI = rotation_boxplus(value.R_WI, dx.segment<3>(kTheta));
  value.p_IinW += dx.segment<3>(kP);
  value.v_IinW += dx.segment<3>(kV);
  value.b_g += dx.segment<3>(kBg);
  value.b_a += dx.segment<3>(kBa);
}

}  // namespace viso::filter
