#include <gtest/gtest.h>
#include <fstream>

#include "policy/config.h"
#include "util/error.h"

using namespace dpga::policy;
using nlohmann::json;

static json m7() {
  std::ifstream f("models/configs/m7.json");
  json j;
  f >> j;
  return j;
}

TEST(Config, ShippedConfigsLoadAndRoundTrip) {
  for (const char* p : {"models/configs/m7.json", "models/configs/paper.json"}) {
    PolicyConfig c = PolicyConfig::load(p);
    EXPECT_EQ(PolicyConfig::from_json(c.to_json()).to_json(), c.to_json()) << p;
  }
  PolicyConfig c = PolicyConfig::load("models/configs/m7.json");
  EXPECT_EQ(c.backbone.stride(), 16);
  EXPECT_EQ(c.feature_rows(), 6);
  EXPECT_EQ(c.feature_cols(), 8);
  EXPECT_EQ(PolicyConfig::load("models/configs/paper.json").backbone.stride(), 32);
}

static std::string error_of(const json& j) {
  try {
    PolicyConfig::from_json(j);
  } catch (const dpga::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Config, UnknownKeyNamesTheKey) {
  json j = m7();
  j["unet"]["kernel"] = 5;
  EXPECT_EQ(error_of(j), "config: unknown key 'unet.kernel'");
  j = m7();
  j["learning_rate"] = 1;
  EXPECT_EQ(error_of(j), "config: unknown key 'learning_rate'");
}

TEST(Config, MissingAndMistypedKeys) {
  json j = m7();
  j["train"].erase("lr");
  EXPECT_EQ(error_of(j), "config: missing key 'train.lr'");
  j = m7();
  j["attention"]["heads"] = "four";
  EXPECT_NE(error_of(j).find("attention.heads' has the wrong type"), std::string::npos);
}

TEST(Config, SemanticChecks) {
  json j = m7();
  j["image_width"] = 100;
  EXPECT_NE(error_of(j).find("multiple of the backbone stride"), std::string::npos);
  j = m7();
  j["attention"]["heads"] = 3;
  EXPECT_NE(error_of(j).find("divisible by heads"), std::string::npos);
  j = m7();
  j["loss"]["routing_override_prob"] = 1.5;
  EXPECT_NE(error_of(j).find("routing_override_prob"), std::string::npos);
  j = m7();
  j["loss"]["routing_per"] = "frame";
  EXPECT_NE(error_of(j).find("loss.routing_per must be"), std::string::npos);
}

TEST(Config, KeypointNoiseIsOptionalNonNegativeAndRoundTrips) {
  json j = m7();
  j["loss"].erase("keypoint_noise_px");  // configs before session 9
  EXPECT_EQ(PolicyConfig::from_json(j).loss.keypoint_noise_px, 0.0);
  j["loss"]["keypoint_noise_px"] = 2.5;
  EXPECT_EQ(PolicyConfig::from_json(PolicyConfig::from_json(j).to_json()).loss.keypoint_noise_px, 2.5);
  j["loss"]["keypoint_noise_px"] = -1;
  EXPECT_NE(error_of(j).find("loss.keypoint_noise_px must be >= 0"), std::string::npos);
}

TEST(Config, RoutingPerIsOptionalAndRoundTrips) {
  json j = m7();
  j["loss"].erase("routing_per");  // configs before session 7
  EXPECT_EQ(PolicyConfig::from_json(j).loss.routing_per, "slot");
  j["loss"]["routing_per"] = "keypoint";
  const PolicyConfig c = PolicyConfig::from_json(j);
  EXPECT_EQ(c.loss.routing_per, "keypoint");
  EXPECT_EQ(PolicyConfig::from_json(c.to_json()).loss.routing_per, "keypoint");
}

TEST(Config, ActSectionIsOptionalStrictAndRoundTrips) {
  json j = m7();
  EXPECT_EQ(PolicyConfig::from_json(j).act.latent_dim, 32);
  EXPECT_EQ(PolicyConfig::from_json(j).act.kl_weight, 10.0);
  j.erase("act");  // configs (and checkpoints) before session 16: ACT's defaults
  const PolicyConfig c = PolicyConfig::from_json(j);
  EXPECT_EQ(c.act.latent_dim, 32);
  EXPECT_EQ(c.act.kl_weight, 10.0);
  j["act"] = {{"latent_dim", 8}, {"kl_weight", 1.0}};
  EXPECT_EQ(PolicyConfig::from_json(PolicyConfig::from_json(j).to_json()).act.latent_dim, 8);
  j["act"]["beta"] = 1;
  EXPECT_NE(error_of(j).find("unknown key 'act.beta'"), std::string::npos);
  j["act"].erase("beta");
  j["act"].erase("kl_weight");
  EXPECT_NE(error_of(j).find("missing key 'act.kl_weight'"), std::string::npos);
  j["act"] = {{"latent_dim", 0}, {"kl_weight", 1.0}};
  EXPECT_NE(error_of(j).find("'act.latent_dim' must be > 0"), std::string::npos);
  j["act"] = {{"latent_dim", 4}, {"kl_weight", -1.0}};
  EXPECT_NE(error_of(j).find("act.kl_weight must be >= 0"), std::string::npos);
}

TEST(Config, Variants) {
  for (const char* n : {"default", "coord", "no-routing", "no-attn-sup", "dp", "mop-box", "mop-point", "act"})
    EXPECT_EQ(variant_name(parse_variant(n)), n);
  EXPECT_FALSE(variant_is_diffusion(Variant::kAct));
  EXPECT_TRUE(variant_is_diffusion(Variant::kDp));
  EXPECT_THROW(parse_variant("dp-ga"), dpga::Error);
}
