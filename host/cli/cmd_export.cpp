// `dpga export`: a weights-only copy of a training checkpoint for evaluation, quantization and
// shipping (models/): the metadata (config, variant, normalizers, history) and the EMA weights,
// without the raw weights and the AdamW moments (a quarter of the size; it cannot be resumed).
// The task is written into the metadata, so the file stays usable without its dataset.
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "data/dataset.h"
#include "policy/checkpoint.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace {

using namespace dpga;

struct Args {
  std::string ckpt, out, task;
  double ddim_eta = -1;
  bool json = false;
} args;

void run() {
  check_writable_destination(args.out);
  policy::Checkpoint in = policy::load_checkpoint(args.ckpt);
  policy::Checkpoint out;
  out.meta = in.meta;
  std::string task = args.task;
  if (task.empty() && in.meta.contains("task") && in.meta["task"].is_string()) task = in.meta["task"].get<std::string>();
  if (task.empty() && in.meta.contains("dataset") && in.meta["dataset"].is_string()) {
    const std::string ds = in.meta["dataset"].get<std::string>();
    std::error_code ec;
    if (std::filesystem::exists(ds, ec)) task = data::read_dataset_info(ds).task;
  }
  require(!task.empty(), "export: the checkpoint's dataset is not at hand; say the task with --task");
  out.meta["task"] = task;
  out.meta["exported_from"] = args.ckpt;
  out.meta["weights_only"] = true;
  if (args.ddim_eta >= 0) {
    // The sampler's eta is an inference choice (the network is the same): record it in the config.
    require(args.ddim_eta <= 1, "export: --ddim-eta must be in [0, 1]");
    require(out.meta.contains("config") && out.meta["config"].contains("diffusion"), "export: the checkpoint has no config");
    out.meta["config"]["diffusion"]["ddim_eta"] = args.ddim_eta;
  }
  size_t kept = 0;
  for (policy::NamedTensor& t : in.tensors)
    if (t.name.rfind("ema/", 0) == 0) out.tensors.push_back(std::move(t)), ++kept;
  require(kept > 0, "export: '" + args.ckpt + "' holds no EMA weights");
  policy::save_checkpoint(args.out, out);
  const auto bytes = std::filesystem::file_size(args.out);
  if (args.json)
    std::printf("%s\n", nlohmann::json({{"out", args.out}, {"tensors", kept}, {"bytes", bytes}, {"task", task},
                                        {"step", out.meta.value("step", 0)}}).dump(2).c_str());
  else
    std::printf("wrote %s (%zu EMA tensors, %ju bytes, task %s, step %d)\n", args.out.c_str(), kept,
                static_cast<uintmax_t>(bytes), task.c_str(), out.meta.value("step", 0));
}

cli::Command export_command("export", "weights-only copy of a checkpoint (EMA weights + metadata) for models/",
                            [](CLI::App& app) {
  app.add_option("--ckpt", args.ckpt, "training checkpoint (RUN/final.ckpt or last.ckpt)")->required();
  app.add_option("--out", args.out, "output checkpoint")->required();
  app.add_option("--task", args.task, "task to record (default: from the checkpoint's dataset)");
  app.add_option("--ddim-eta", args.ddim_eta, "DDIM eta in [0, 1] to record in the config (default: keep the checkpoint's)");
  cli::add_json_flag(app, args.json);
  app.callback(run);
}, 40);

}  // namespace
