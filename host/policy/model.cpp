// Model::create: the float networks of policy_net.h behind the Model interface of model.h.
#include "policy/model.h"

#include "policy/policy_net.h"
#include "util/error.h"

namespace dpga::policy {
namespace {

class NetModel final : public Model {
 public:
  explicit NetModel(std::unique_ptr<PolicyNet<float>> net) : net_(std::move(net)) {}
  const PolicyConfig& config() const override { return net_->config(); }
  Variant variant() const override { return net_->variant(); }
  nn::ParamList<float>& params() override { return net_->params(); }
  void set_training(bool on) override { net_->set_training(on); }
  LossTerms forward_backward(const Batch& batch, const StepNoise& noise) override {
    return net_->run(batch, noise, true);
  }
  LossTerms loss(const Batch& batch, const StepNoise& noise) override { return net_->run(batch, noise, false); }
  void encode_frame(const float* images, FrameEncoding& out) override { net_->encode_frame(images, out); }
  void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                 float* cond) override {
    net_->condition(frames, state, overrides, cond);
  }
  StageTimes stage_times() const override { return net_->stage_times(); }
  void reset_stage_times() override { net_->reset_stage_times(); }
  int cond_dim() const override { return net_->cond_dim(); }
  void predict_eps(const float* x, int t, const float* cond, float* eps) override {
    net_->predict_eps(x, t, cond, eps);
  }

  bool predicts_actions() const override { return net_->predicts_actions(); }
  void predict_actions(const float* cond, float* actions) override { net_->predict_actions(cond, actions); }

  PolicyNet<float>& net() { return *net_; }

 private:
  std::unique_ptr<PolicyNet<float>> net_;
};

}  // namespace

void Model::predict_actions(const float*, float*) {
  throw Error("variant '" + variant_name(variant()) + "' is a diffusion policy: it has no predict_actions (sample with predict_eps)");
}

PolicyNet<float>& policy_net_of(Model& model) {
  auto* m = dynamic_cast<NetModel*>(&model);
  require(m != nullptr, "policy_net_of: the model was not made by Model::create");
  return m->net();
}

std::unique_ptr<Model> Model::create(const PolicyConfig& cfg, Variant variant, uint64_t init_seed) {
  return std::make_unique<NetModel>(make_policy_net<float>(cfg, variant, init_seed));
}

}  // namespace dpga::policy
