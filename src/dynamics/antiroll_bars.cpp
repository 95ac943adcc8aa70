#include "dynamics/body_points.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/force_element.hpp"
#include "dynamics/force_elements.hpp"
#include "dynamics/kinematics.hpp"

namespace loopsim {

namespace {

// h = u·(P − O) for the bar's frame (u, O) and a body point, with its gradients for the point's
// body (g_p) and for the frame body (g_f).
double height(const VecX& q, const AntiRollBar& bar, int body, const Vec3& s, Row6* g_p, Row6* g_f) {
  const PointState P = point_state(q, {}, body, s);
  Vec3 u = bar.up, O = bar.o;
  Transform X;
  if (bar.frame != kGround) {
    X = body_pose(q, bar.frame);
    u = X.R * bar.up;
    O = X * bar.o;
  }
  const Vec3 d = P.p - O;
  if (g_p) *g_p = u.transpose() * P.J;
  if (g_f) {
    // ∂(u·(P − O))/∂(δr, δθ) of the frame: −uᵀ for δr; u = A u', O = r + A o', so the rotation
    // part is (−A[u']×)ᵀ-type terms: d·(−A[u']×) − u·(−A[o']×) in row form.
    g_f->setZero();
    if (bar.frame != kGround) {
      g_f->leftCols<3>() = -u.transpose();
      g_f->rightCols<3>() = -d.transpose() * X.R * skew(bar.up) + u.transpose() * X.R * skew(bar.o);
    }
  }
  return u.dot(d);
}

}  // namespace

double antiroll_height_difference(const AntiRollBar& bar, const VecX& q) {
  return height(q, bar, bar.left, bar.s_L, nullptr, nullptr) - height(q, bar, bar.right, bar.s_R, nullptr, nullptr);
}

void add_antiroll_forces(const Model& model, const std::vector<double>& offsets, const VecX& q, VecX& Q) {
  for (size_t k = 0; k < model.antiroll_bars.size(); ++k) {
    const AntiRollBar& bar = model.antiroll_bars[k];
    Row6 gL, gR, gfL, gfR;
    const double delta = height(q, bar, bar.left, bar.s_L, &gL, &gfL) - height(q, bar, bar.right, bar.s_R, &gR, &gfR) - offsets[k];
    const double F = -bar.stiffness * delta;  // generalized force along Δ: −∂V/∂Δ
    add_body(Q, bar.left, gL, F);
    add_body(Q, bar.right, gR, -F);
    add_body(Q, bar.frame, gfL - gfR, F);
  }
}

double antiroll_potential(const Model& model, const std::vector<double>& offsets, const VecX& q) {
  double V = 0.0;
  for (size_t k = 0; k < model.antiroll_bars.size(); ++k) {
    const double delta = antiroll_height_difference(model.antiroll_bars[k], q) - offsets[k];
    V += 0.5 * model.antiroll_bars[k].stiffness * delta * delta;
  }
  return V;
}

namespace {
// The model's <antiroll_bar>s (`antiroll`), each with its h_L − h_R at the file's zero pose.
class AntiRollBars final : public ForceElement {
 public:
  bool listed_by_default(std::string_view, const Model& model) const override { return !model.antiroll_bars.empty(); }
  void make(std::string_view, const Model& model, const Scene&, Effects& e) const override {
    e.antiroll = true;
    const VecX q0 = forward_kinematics(model, {});
    for (const AntiRollBar& bar : model.antiroll_bars) e.antiroll_offsets.push_back(antiroll_height_difference(bar, q0));
  }
  bool active(const Effects& e) const override { return e.antiroll; }
  void add_forces(const Model& model, const Effects& e, double, const VecX& q, const VecX&, const VecX&, VecX& Q) const override {
    add_antiroll_forces(model, e.antiroll_offsets, q, Q);
  }
  bool conservative(const Effects&) const override { return true; }
  double potential(const Model& model, const Effects& e, const VecX& q) const override {
    return antiroll_potential(model, e.antiroll_offsets, q);
  }
};
}  // namespace

const ForceElement& antiroll_bar_element() {
  static const AntiRollBars element;
  return element;
}

}  // namespace loopsim
