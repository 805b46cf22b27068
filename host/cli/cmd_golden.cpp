// `dpga golden`: golden vectors of the host integer reference for a .dpga model
// (tests/golden/README.md), the input of the target library's bit-exactness tests.
#include <cstdio>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "dpga_shared/crc32.h"
#include "quant/golden.h"
#include "quant/model_blob.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace {

using namespace dpga;

struct Args {
  std::string model, out;
  int cases = 20, frames = 6;
  unsigned long long seed = 2026;
  bool json = false;
} args;

void run() {
  check_writable_destination(args.out);
  std::ifstream f(args.model, std::ios::binary);
  require(f.good(), "cannot open model '" + args.model + "'");
  const std::vector<uint8_t> blob((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const quant::QuantizedModel m = quant::parse_blob(blob.data(), blob.size());
  quant::GoldenOptions opt;
  opt.cases = args.cases;
  opt.frames = args.frames;
  opt.seed = args.seed;
  const std::vector<uint8_t> bytes = quant::serialize_golden(quant::make_golden(m, blob, opt));
  write_file_atomically(args.out, bytes);
  if (args.json)
    std::printf("%s\n", nlohmann::json({{"out", args.out}, {"bytes", bytes.size()}, {"cases", args.cases},
                                        {"model_crc32", crc32(blob.data(), blob.size())}}).dump(2).c_str());
  else
    std::printf("wrote %s (%zu bytes, %d cases, %d frames)\n", args.out.c_str(), bytes.size(), args.cases, args.frames);
}

cli::Command golden_command("golden", "write golden vectors of the integer reference for a .dpga model", [](CLI::App& app) {
  app.add_option("--model", args.model, "the .dpga model")->required();
  app.add_option("--out", args.out, "output golden file")->required();
  app.add_option("--cases", args.cases, "policy-step cases")->check(CLI::Range(1, 1000));
  app.add_option("--frames", args.frames, "distinct frames shared by the cases")->check(CLI::Range(1, 100));
  app.add_option("--seed", args.seed, "seed of frames, states, overrides and noise");
  cli::add_json_flag(app, args.json);
  app.callback(run);
}, 45);

}  // namespace
