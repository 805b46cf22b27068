#include "policy/config.h"

#include <cmath>
#include <fstream>
#include <set>

#include "util/error.h"

namespace dpga::policy {
namespace {

using nlohmann::json;

// Reads the fields of one JSON object, remembering which keys were consumed, so that the
// leftovers can be reported as unknown.
class Reader {
 public:
  Reader(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    require(j_.is_object(), "config: '" + where_ + "' must be an object");
  }
  template <typename T>
  void get(const char* key, T& out) {
    seen_.insert(key);
    auto it = j_.find(key);
    require(it != j_.end(), "config: missing key '" + path(key) + "'");
    try {
      out = it->template get<T>();
    } catch (const json::exception&) {
      throw Error("config: key '" + path(key) + "' has the wrong type (" + it->dump() + ")");
    }
  }
  // A key added after checkpoints were written with the config: absent keeps `out`'s default.
  template <typename T>
  void get_optional(const char* key, T& out) {
    if (j_.find(key) != j_.end()) get(key, out);
    seen_.insert(key);
  }
  // A section added after checkpoints were written with the config: nullptr when absent.
  const json* sub_optional(const char* key) {
    seen_.insert(key);
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& sub(const char* key) {
    seen_.insert(key);
    auto it = j_.find(key);
    require(it != j_.end(), "config: missing section '" + path(key) + "'");
    return *it;
  }
  std::string path(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }
  void done() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      require(seen_.count(it.key()) != 0, "config: unknown key '" + path(it.key()) + "'");
  }

 private:
  const json& j_;
  std::string where_;
  std::set<std::string> seen_;
};

void check_positive(int v, const std::string& key) { require(v > 0, "config: '" + key + "' must be > 0"); }

}  // namespace

PolicyConfig PolicyConfig::from_json(const json& j) {
  PolicyConfig c;
  Reader r(j, "");
  r.get("name", c.name);
  r.get("cameras", c.cameras);
  r.get("image_width", c.image_width);
  r.get("image_height", c.image_height);
  r.get("obs_horizon", c.obs_horizon);
  r.get("action_horizon", c.action_horizon);
  r.get("action_execute", c.action_execute);
  r.get("state_dim", c.state_dim);
  r.get("action_dim", c.action_dim);
  {
    Reader b(r.sub("backbone"), "backbone");
    b.get("stage_widths", c.backbone.stage_widths);
    b.get("blocks_per_stage", c.backbone.blocks_per_stage);
    b.done();
  }
  {
    Reader a(r.sub("attention"), "attention");
    a.get("d_model", c.attention.d_model);
    a.get("heads", c.attention.heads);
    a.get("ffn_dim", c.attention.ffn_dim);
    a.get("encoder_layers", c.attention.encoder_layers);
    a.get("decoder_layers", c.attention.decoder_layers);
    a.get("dropout", c.attention.dropout);
    a.get("keypoints_per_camera", c.attention.keypoints_per_camera);
    a.done();
  }
  {
    Reader u(r.sub("unet"), "unet");
    u.get("down_dims", c.unet.down_dims);
    u.get("kernel_size", c.unet.kernel_size);
    u.get("groups", c.unet.groups);
    u.get("step_embed_dim", c.unet.step_embed_dim);
    u.done();
  }
  {
    Reader d(r.sub("diffusion"), "diffusion");
    d.get("train_steps", c.diffusion.train_steps);
    d.get("beta_schedule", c.diffusion.beta_schedule);
    d.get("clip_sample", c.diffusion.clip_sample);
    d.get("ddim_steps", c.diffusion.ddim_steps);
    d.get_optional("ddim_eta", c.diffusion.ddim_eta);  // session 3; older configs mean eta = 0
    d.done();
  }
  {
    Reader l(r.sub("loss"), "loss");
    l.get("w_diff", c.loss.w_diff);
    l.get("w_kp", c.loss.w_kp);
    l.get("w_feat", c.loss.w_feat);
    l.get("routing_override_prob", c.loss.routing_override_prob);
    l.get_optional("routing_per", c.loss.routing_per);  // session 7; older configs mean "slot"
    l.get_optional("keypoint_noise_px", c.loss.keypoint_noise_px);  // session 9; older configs: 0
    l.done();
  }
  if (const json* act = r.sub_optional("act")) {  // session 16; older configs: the defaults
    Reader a(*act, "act");
    a.get("latent_dim", c.act.latent_dim);
    a.get("kl_weight", c.act.kl_weight);
    a.done();
  }
  {
    Reader t(r.sub("train"), "train");
    t.get("batch_size", c.train.batch_size);
    t.get("lr", c.train.lr);
    t.get("weight_decay", c.train.weight_decay);
    t.get("warmup_steps", c.train.warmup_steps);
    t.get("steps", c.train.steps);
    t.get("ema_power", c.train.ema_power);
    t.get("ema_max", c.train.ema_max);
    t.get("grad_clip", c.train.grad_clip);
    t.get("checkpoint_every", c.train.checkpoint_every);
    t.get("seed", c.train.seed);
    t.get("threads", c.train.threads);
    t.done();
  }
  r.done();

  // Semantic checks.
  require(!c.cameras.empty(), "config: 'cameras' must name at least one camera");
  for (auto [v, k] : {std::pair{c.image_width, "image_width"}, {c.image_height, "image_height"},
                      {c.obs_horizon, "obs_horizon"}, {c.action_horizon, "action_horizon"},
                      {c.action_execute, "action_execute"}, {c.state_dim, "state_dim"},
                      {c.action_dim, "action_dim"}, {c.backbone.blocks_per_stage, "backbone.blocks_per_stage"},
                      {c.attention.d_model, "attention.d_model"}, {c.attention.heads, "attention.heads"},
                      {c.attention.ffn_dim, "attention.ffn_dim"},
                      {c.attention.keypoints_per_camera, "attention.keypoints_per_camera"},
                      {c.unet.kernel_size, "unet.kernel_size"}, {c.unet.groups, "unet.groups"},
                      {c.unet.step_embed_dim, "unet.step_embed_dim"},
                      {c.diffusion.train_steps, "diffusion.train_steps"},
                      {c.diffusion.ddim_steps, "diffusion.ddim_steps"}, {c.train.batch_size, "train.batch_size"},
                      {c.train.steps, "train.steps"}, {c.train.checkpoint_every, "train.checkpoint_every"},
                      {c.train.threads, "train.threads"}, {c.act.latent_dim, "act.latent_dim"}})
    check_positive(v, k);
  require(!c.backbone.stage_widths.empty(), "config: 'backbone.stage_widths' must not be empty");
  require(c.image_width % c.backbone.stride() == 0 && c.image_height % c.backbone.stride() == 0,
          "config: image size must be a multiple of the backbone stride " + std::to_string(c.backbone.stride()));
  require(c.attention.d_model % c.attention.heads == 0, "config: attention.d_model must be divisible by heads");
  require(c.attention.d_model % 4 == 0, "config: attention.d_model must be divisible by 4 (2D sine embedding)");
  require(c.unet.down_dims.size() >= 2, "config: 'unet.down_dims' needs at least 2 levels");
  for (int d : c.unet.down_dims)
    require(d > 0 && d % c.unet.groups == 0, "config: every unet.down_dims entry must be a multiple of unet.groups");
  require(c.action_horizon % (1 << (c.unet.down_dims.size() - 1)) == 0,
          "config: action_horizon must be divisible by 2^(levels-1) of the U-Net");
  require(c.action_execute <= c.action_horizon, "config: action_execute must be <= action_horizon");
  require(c.diffusion.ddim_steps <= c.diffusion.train_steps, "config: diffusion.ddim_steps must be <= train_steps");
  require(c.diffusion.ddim_eta >= 0 && c.diffusion.ddim_eta <= 1, "config: diffusion.ddim_eta must be in [0, 1]");
  require(c.loss.routing_override_prob >= 0 && c.loss.routing_override_prob <= 1,
          "config: loss.routing_override_prob must be in [0, 1]");
  require_routing_per(c.loss.routing_per, "config: loss.routing_per");
  require(std::isfinite(c.loss.keypoint_noise_px) && c.loss.keypoint_noise_px >= 0,
          "config: loss.keypoint_noise_px must be >= 0");
  require(c.attention.dropout >= 0 && c.attention.dropout < 1, "config: attention.dropout must be in [0, 1)");
  require(std::isfinite(c.act.kl_weight) && c.act.kl_weight >= 0, "config: act.kl_weight must be >= 0");
  return c;
}

void require_routing_per(const std::string& value, const std::string& what) {
  require(value == "slot" || value == "keypoint", what + " must be slot or keypoint, not '" + value + "'");
}

PolicyConfig PolicyConfig::load(const std::string& path) {
  std::ifstream f(path);
  require(static_cast<bool>(f), "cannot open config '" + path + "'");
  json j;
  try {
    f >> j;
  } catch (const json::exception& e) {
    throw Error("config '" + path + "' is not valid JSON: " + e.what());
  }
  return from_json(j);
}

json PolicyConfig::to_json() const {
  return json{{"name", name},
              {"cameras", cameras},
              {"image_width", image_width},
              {"image_height", image_height},
              {"obs_horizon", obs_horizon},
              {"action_horizon", action_horizon},
              {"action_execute", action_execute},
              {"state_dim", state_dim},
              {"action_dim", action_dim},
              {"backbone",
               {{"stage_widths", backbone.stage_widths},
                {"blocks_per_stage", backbone.blocks_per_stage}}},
              {"attention",
               {{"d_model", attention.d_model},
                {"heads", attention.heads},
                {"ffn_dim", attention.ffn_dim},
                {"encoder_layers", attention.encoder_layers},
                {"decoder_layers", attention.decoder_layers},
                {"dropout", attention.dropout},
                {"keypoints_per_camera", attention.keypoints_per_camera}}},
              {"unet",
               {{"down_dims", unet.down_dims},
                {"kernel_size", unet.kernel_size},
                {"groups", unet.groups},
                {"step_embed_dim", unet.step_embed_dim}}},
              {"diffusion",
               {{"train_steps", diffusion.train_steps},
                {"beta_schedule", diffusion.beta_schedule},
                {"clip_sample", diffusion.clip_sample},
                {"ddim_steps", diffusion.ddim_steps},
                {"ddim_eta", diffusion.ddim_eta}}},
              {"loss",
               {{"w_diff", loss.w_diff},
                {"w_kp", loss.w_kp},
                {"w_feat", loss.w_feat},
                {"routing_override_prob", loss.routing_override_prob},
                {"routing_per", loss.routing_per},
                {"keypoint_noise_px", loss.keypoint_noise_px}}},
              {"act", {{"latent_dim", act.latent_dim}, {"kl_weight", act.kl_weight}}},
              {"train",
               {{"batch_size", train.batch_size},
                {"lr", train.lr},
                {"weight_decay", train.weight_decay},
                {"warmup_steps", train.warmup_steps},
                {"steps", train.steps},
                {"ema_power", train.ema_power},
                {"ema_max", train.ema_max},
                {"grad_clip", train.grad_clip},
                {"checkpoint_every", train.checkpoint_every},
                {"seed", train.seed},
                {"threads", train.threads}}}};
}

static const std::pair<Variant, const char*> kVariants[] = {
    {Variant::kDefault, "default"}, {Variant::kCoord, "coord"},   {Variant::kNoRouting, "no-routing"},
    {Variant::kNoAttnSup, "no-attn-sup"}, {Variant::kDp, "dp"}, {Variant::kMopBox, "mop-box"},
    {Variant::kMopPoint, "mop-point"}, {Variant::kAct, "act"}};

Variant parse_variant(const std::string& name) {
  std::string all;
  for (auto& [v, n] : kVariants) {
    if (name == n) return v;
    all += (all.empty() ? "" : ", ") + std::string(n);
  }
  throw Error("unknown variant '" + name + "' (" + all + ")");
}

std::string variant_name(Variant v) {
  for (auto& [vv, n] : kVariants)
    if (vv == v) return n;
  return "?";
}

}  // namespace dpga::policy
