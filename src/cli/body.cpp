// `mobileposer body`: describe a body model; export it in the SMPL npz layout.
#include <ATen/ATen.h>

#include <iostream>

#include "body/body_model.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "io/table.h"

namespace mp::cli {

int run_body(int argc, char** argv) {
  auto options =
      make_options("body",
                   "Describe a body model (default: the built-in body): vertices, joints,\n"
                   "height and sensor sites; --export writes it as an SMPL-layout .npz.");
  options.add_options()("body-model", "SMPL-layout body model .npz (default: the built-in body)",
                        cxxopts::value<std::string>())(
      "export", "write the model as an SMPL-layout .npz", cxxopts::value<std::string>());
  cxxopts::ParseResult result;
  if (!parse(options, argc, argv, "mobileposer body --export builtin_body.npz", result)) return 0;
  apply_common(result);
  const auto model = body::BodyModel::load(
      result.count("body-model") ? result["body-model"].as<std::string>() : "");
  const auto y = model->v_template().select(1, 1);
  std::cout << "body model " << model->name() << ": " << model->num_vertices() << " vertices, "
            << model->faces().size(0) << " faces, 24 joints, height "
            << io::format_fixed((y.max() - y.min()).item<double>(), 3) << " m, sha256 "
            << model->sha256() << "\n\n";
  io::Table sites({"sensor site", "vertex", "rest position (m, root at origin)"});
  for (const auto& [site, id] : model->sensor_sites()) {
    const auto p = (model->v_template()[id] - model->stored_rest_joints()[0]);
    sites.add_row({site, std::to_string(id),
                   io::format_fixed(p[0].item<double>(), 3) + ", " +
                       io::format_fixed(p[1].item<double>(), 3) + ", " +
                       io::format_fixed(p[2].item<double>(), 3)});
  }
  std::cout << sites.markdown();
  if (result.count("export")) {
    const auto path = result["export"].as<std::string>();
    body::save_npz(*model, path);
    print_wrote(path, std::to_string(model->num_vertices()) + " vertices");
  }
  return 0;
}

}  // namespace mp::cli
